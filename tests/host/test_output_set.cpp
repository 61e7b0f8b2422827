// test_output_set.cpp — OutputSet, the host's way of writing a command's
// files together or not at all: nothing at a path before commit, nothing left
// after a discard or a failed add (no temporary, no folder made for it), the
// same file refused twice, devices committed before the renames.
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <stdexcept>
#include <string>

#include "io/json_io.hpp"
#include "io/output_set.hpp"

// CMocka last: its macros (fail, ...) clash with the C++ library.
#include <cstdarg>
#include <cstddef>
#include <csetjmp>
#include <cstdint>
extern "C" {
#include <cmocka.h>

#include "support/temp_dir.hpp"
}

#include "support/error_of.hpp"

namespace {

namespace fs = std::filesystem;
using namespace axcam;


void put(const std::string& path, const std::string& text) { std::ofstream(path) << text; }

void expect_in(const std::string& text, const std::string& part)
{
    if (text.find(part) == std::string::npos) fail_msg("'%s' lacks '%s'", text.c_str(), part.c_str());
}

void test_nothing_before_commit(void**)
{
    TempDir dir;
    put(dir.file("old.json"), "old\n");
    OutputSet set;
    set.add(dir.file("new/cam.axc"), "camera");
    set.add(dir.file("old.json"), "new\n");
    assert_false(fs::exists(dir.file("new/cam.axc")));
    assert_string_equal(read_text_file(dir.file("old.json")).c_str(), "old\n");
    assert_int_equal(dir.entries_below(), 4);  // new/, its temporary, old.json, its temporary
    set.commit();
    assert_string_equal(read_text_file(dir.file("new/cam.axc")).c_str(), "camera");
    assert_string_equal(read_text_file(dir.file("old.json")).c_str(), "new\n");
    assert_int_equal(dir.entries_below(), 3);  // no temporary left
}

void test_discarded_without_commit(void**)
{
    TempDir dir;
    put(dir.file("old.json"), "old\n");
    {
        OutputSet set;
        set.add(dir.file("made/deeper/a.png"), "a");
        set.add(dir.file("made/deeper/b.png"), "b");
        set.add(dir.file("old.json"), "new\n");
    }
    assert_string_equal(read_text_file(dir.file("old.json")).c_str(), "old\n");
    assert_int_equal(dir.entries_below(), 1);  // the folders made for the files went with them
}

// A file that cannot be staged: the message names it and the cause; what
// was staged before it is still only staged.
void test_failed_add(void**)
{
    TempDir dir;
    put(dir.file("file.txt"), "x");
    OutputSet set;
    set.add(dir.file("rw/cam.axc"), "camera");
    const std::string msg = error_of([&] { set.add(dir.file("file.txt/rep.json"), "{}"); });
    expect_in(msg, dir.file("file.txt/rep.json"));
    expect_in(msg, std::strerror(ENOTDIR));
    assert_false(fs::exists(dir.file("rw/cam.axc")));
}

void test_same_file_twice(void**)
{
    TempDir dir;
    OutputSet set;
    set.add(dir.file("cam.axc"), "camera");
    bool refused = false;
    try {
        set.add(dir.path.string() + "/./cam.axc", "report");
    } catch (const std::invalid_argument& e) {
        refused = true;
        expect_in(e.what(), "written twice");
    }
    assert_true(refused);
    // through a link, also a dangling one (its file is the one to be made)
    fs::create_symlink("cam.axc", dir.file("link.axc"));
    assert_false(error_of([&] { set.add(dir.file("link.axc"), "x"); }).empty());
    assert_true(same_output(dir.file("link.axc"), dir.file("sub/../cam.axc")));
    assert_false(same_output(dir.file("link.axc"), dir.file("other.axc")));
    set.commit();
    assert_string_equal(read_text_file(dir.file("cam.axc")).c_str(), "camera");
}

// A full device fails at commit: it is written before any rename, so the
// regular file staged with it is not replaced. The device node lives in the
// test's folder (needs root, as mknod does; skipped otherwise).
void test_device_first(void**)
{
    TempDir dir;
    const std::string full = dir.file("full");
    if (mknod(full.c_str(), S_IFCHR | 0666, makedev(1, 7)) != 0) {
        skip();
        return;
    }
    put(dir.file("cam.axc"), "old");
    OutputSet set;
    set.add(dir.file("cam.axc"), "new");
    set.add(full, "report");
    const std::string msg = error_of([&] { set.commit(); });
    expect_in(msg, full);
    expect_in(msg, std::strerror(ENOSPC));
    assert_string_equal(read_text_file(dir.file("cam.axc")).c_str(), "old");
    assert_int_equal(dir.entries_below(), 2);  // the temporary went at the failure
}

}  // namespace

int main()
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_nothing_before_commit),
        cmocka_unit_test(test_discarded_without_commit),
        cmocka_unit_test(test_failed_add),
        cmocka_unit_test(test_same_file_twice),
        cmocka_unit_test(test_device_first),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
