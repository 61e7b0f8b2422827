// temp_dir.hpp — a host test's own temporary folder: a fresh directory under
// the system's temporary directory, removed with everything in it afterwards.
#pragma once

#include <stdlib.h>

#include <filesystem>
#include <iterator>
#include <string>

struct TempDir {
    std::filesystem::path path;
    explicit TempDir(const char* prefix = "axcam-test")
    {
        std::string t = (std::filesystem::temp_directory_path() / (std::string(prefix) + "-XXXXXX")).string();
        if (!mkdtemp(t.data())) fail_msg("mkdtemp failed");
        path = t;
    }
    ~TempDir()
    {
        std::error_code ec;
        std::filesystem::remove_all(path, ec);
    }
    TempDir(const TempDir&) = delete;
    TempDir& operator=(const TempDir&) = delete;
    std::string file(const std::string& name) const { return (path / name).string(); }
    // Entries directly in the folder, and below it at any depth.
    size_t entries() const
    {
        using It = std::filesystem::directory_iterator;
        return size_t(std::distance(It(path), It()));
    }
    size_t entries_below() const
    {
        using It = std::filesystem::recursive_directory_iterator;
        return size_t(std::distance(It(path), It()));
    }
};
