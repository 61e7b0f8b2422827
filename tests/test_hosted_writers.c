/* Hosted writers and what is at the output path: FIFOs written in place,
   symbolic links followed, folders refused, missing folders created, modes
   as for any new file, errno telling the real cause of AXC_E_IO; and the two
   phases that let several files land together or not at all: stage, then
   commit or discard. */
#define _XOPEN_SOURCE 700
#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <ftw.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>
#include "support/test_util.h"
#include "support/fixtures.h"

static char dir[256];
static axc_params params;
static unsigned char encoded[AXC_FILE_MAX_SIZE];
static size_t encoded_size;

static int setup(void **state)
{
    (void)state;
    strcpy(dir, "/tmp/axcam-writers-XXXXXX");
    fixture_params(FIXTURE_CENTRAL6, &params);
    encoded_size = axc_params_encoded_size(&params);
    if (axc_params_encode(&params, encoded, sizeof encoded, 0) != AXC_OK) return -1;
    return mkdtemp(dir) ? 0 : -1;
}

static int remove_entry(const char *path, const struct stat *st, int type, struct FTW *ftw)
{
    (void)st, (void)type, (void)ftw;
    return remove(path);
}

static int teardown(void **state)
{
    (void)state;
    return nftw(dir, remove_entry, 16, FTW_DEPTH | FTW_PHYS);
}

static const char *in_dir(char *buf, size_t cap, const char *name)
{
    snprintf(buf, cap, "%s/%s", dir, name);
    return buf;
}

/* The file at path holds exactly the encoded parameters. */
static void expect_written(const char *path)
{
    axc_params back;
    assert_ok(axc_params_read_file(&back, path));
    assert_memory_equal(&back, &params, sizeof params);
}

static void put(const char *path, const char *text)
{
    FILE *fp = fopen(path, "wb");
    assert_non_null(fp);
    fputs(text, fp);
    fclose(fp);
}

static void test_fifo_written_in_place(void **state)
{
    (void)state;
    char path[512];
    in_dir(path, sizeof path, "pipe");
    assert_int_equal(mkfifo(path, 0600), 0);
    /* A reader that is already open, so the writer's open does not block;
       the file is smaller than a pipe's buffer. */
    const int reader = open(path, O_RDONLY | O_NONBLOCK);
    assert_true(reader >= 0);
    assert_ok(axc_params_write_file(&params, path));
    unsigned char got[AXC_FILE_MAX_SIZE];
    const ssize_t n = read(reader, got, sizeof got);
    close(reader);
    assert_int_equal(n, encoded_size);
    assert_memory_equal(got, encoded, encoded_size);
    struct stat st;
    assert_int_equal(lstat(path, &st), 0);
    assert_true(S_ISFIFO(st.st_mode)); /* still a FIFO, not a regular file */
}

static void expect_link_kept(const char *link, const char *target)
{
    struct stat st;
    assert_int_equal(lstat(link, &st), 0);
    assert_true(S_ISLNK(st.st_mode));
    expect_written(target);
}

static void test_symlink_followed(void **state)
{
    (void)state;
    char other[512], target[600], link[512], dangling[600], relative[600];
    in_dir(other, sizeof other, "other");
    assert_int_equal(mkdir(other, 0700), 0);
    /* a link to an existing file in another folder */
    snprintf(target, sizeof target, "%s/cam.axc", other);
    put(target, "old");
    assert_int_equal(symlink(target, in_dir(link, sizeof link, "link.axc")), 0);
    assert_ok(axc_params_write_file(&params, link));
    expect_link_kept(link, target);
    /* a dangling link: the file it names is written */
    snprintf(dangling, sizeof dangling, "%s/new.axc", other);
    assert_int_equal(symlink(dangling, in_dir(link, sizeof link, "dangling.axc")), 0);
    assert_ok(axc_params_write_file(&params, link));
    expect_link_kept(link, dangling);
    /* a relative link, through a second link */
    assert_int_equal(symlink("other/cam.axc", in_dir(link, sizeof link, "relative.axc")), 0);
    snprintf(relative, sizeof relative, "%s/second.axc", dir);
    assert_int_equal(symlink("relative.axc", relative), 0);
    put(target, "old");
    assert_ok(axc_params_write_file(&params, relative));
    expect_link_kept(relative, target);
    expect_link_kept(link, target);
}

static void test_folder_refused(void **state)
{
    (void)state;
    char sub[512], inner[600];
    in_dir(sub, sizeof sub, "sub");
    assert_int_equal(mkdir(sub, 0700), 0);
    snprintf(inner, sizeof inner, "%s/x", sub);
    put(inner, "x");
    errno = 0;
    assert_err(axc_params_write_file(&params, sub), AXC_E_IO);
    assert_int_equal(errno, EISDIR);
    struct stat st;
    assert_int_equal(stat(sub, &st), 0);
    assert_true(S_ISDIR(st.st_mode));
    assert_int_equal(stat(inner, &st), 0);
    assert_int_equal(st.st_size, 1);
}

static void test_missing_folders_created(void **state)
{
    (void)state;
    char path[512];
    assert_ok(axc_params_write_file(&params, in_dir(path, sizeof path, "a/b/cam.axc")));
    expect_written(path);
}

static mode_t mode_of(const char *path)
{
    struct stat st;
    assert_int_equal(stat(path, &st), 0);
    return st.st_mode & 07777;
}

static void test_modes(void **state)
{
    (void)state;
    char path[512];
    const mode_t old_mask = umask(022);
    /* a new file: 0666 & ~umask, as any program's new file */
    assert_ok(axc_params_write_file(&params, in_dir(path, sizeof path, "new.axc")));
    assert_int_equal(mode_of(path), 0644);
    /* a replaced file keeps its mode */
    assert_int_equal(chmod(path, 0640), 0);
    assert_ok(axc_params_write_file(&params, path));
    assert_int_equal(mode_of(path), 0640);
    umask(old_mask);
}

static void test_errno_tells_the_cause(void **state)
{
    (void)state;
    char file[512], path[600];
    in_dir(file, sizeof file, "plain");
    put(file, "x");
    snprintf(path, sizeof path, "%s/cam.axc", file);
    errno = 0;
    assert_err(axc_params_write_file(&params, path), AXC_E_IO);
    assert_int_equal(errno, ENOTDIR);
    if (geteuid() == 0) return; /* root passes permission checks */
    char locked[512];
    in_dir(locked, sizeof locked, "locked");
    assert_int_equal(mkdir(locked, 0500), 0);
    snprintf(path, sizeof path, "%s/cam.axc", locked);
    errno = 0;
    assert_err(axc_params_write_file(&params, path), AXC_E_IO);
    assert_int_equal(errno, EACCES);
    chmod(locked, 0700);
}

/* Entries of a folder, "." and ".." left out. */
static int entries(const char *folder)
{
    DIR *d = opendir(folder);
    assert_non_null(d);
    int n = 0;
    for (struct dirent *e; (e = readdir(d));) n += strcmp(e->d_name, ".") && strcmp(e->d_name, "..");
    closedir(d);
    return n;
}

static void expect_text(const char *path, const char *text)
{
    char got[64] = {0};
    FILE *fp = fopen(path, "rb");
    assert_non_null(fp);
    const size_t n = fread(got, 1, sizeof got - 1, fp);
    fclose(fp);
    assert_int_equal(n, strlen(text));
    assert_string_equal(got, text);
}

static int exists(const char *path)
{
    struct stat st;
    return lstat(path, &st) == 0;
}

/* Staged files change nothing at their paths; commit puts them there and
   leaves no temporary. */
static void test_stage_then_commit(void **state)
{
    (void)state;
    char fresh[512], old[512];
    in_dir(fresh, sizeof fresh, "a/b/cam.axc");
    in_dir(old, sizeof old, "old.axc");
    put(old, "old");
    axc_staged_file *s[2];
    assert_ok(axc_stage_file(&s[0], fresh, encoded, encoded_size));
    assert_ok(axc_stage_file(&s[1], old, encoded, encoded_size));
    assert_false(exists(fresh));
    expect_text(old, "old");
    assert_non_null(axc_staged_temp_path(s[1]));
    assert_true(exists(axc_staged_temp_path(s[1]))); /* written, beside its file */
    assert_int_equal(entries(dir), 3);                /* a/, old.axc, its temporary */
    assert_ok(axc_commit_file(s[0]));
    assert_ok(axc_commit_file(s[1]));
    expect_written(fresh);
    expect_written(old);
    assert_int_equal(entries(dir), 2);
    char folder[512];
    assert_int_equal(entries(in_dir(folder, sizeof folder, "a/b")), 1);
    /* axc_write_file is the two in one */
    assert_ok(axc_write_file(old, "new", 3));
    expect_text(old, "new");
    assert_int_equal(entries(dir), 2);
}

/* Discarded files leave everything as it was: the replaced file, and no
   temporary or folder made for them. */
static void test_discard_leaves_nothing(void **state)
{
    (void)state;
    char fresh[512], sibling[512], old[512];
    in_dir(fresh, sizeof fresh, "new/sub/cam.axc");
    in_dir(sibling, sizeof sibling, "new/sub/report.json");
    in_dir(old, sizeof old, "old.axc");
    put(old, "old");
    axc_staged_file *s[3];
    assert_ok(axc_stage_file(&s[0], fresh, encoded, encoded_size));
    assert_ok(axc_stage_file(&s[1], sibling, "{}", 2)); /* in the folder made for the first */
    assert_ok(axc_stage_file(&s[2], old, encoded, encoded_size));
    for (int k = 2; k >= 0; --k) axc_discard_file(s[k]);
    axc_discard_file(NULL);
    expect_text(old, "old");
    assert_int_equal(entries(dir), 1); /* new/ went with its files */
}

/* A stage that fails leaves nothing behind: no temporary, no folder made
   for it; errno says why. */
static void test_failed_stage_leaves_nothing(void **state)
{
    (void)state;
    char plain[512], path[600];
    in_dir(plain, sizeof plain, "plain");
    put(plain, "x");
    snprintf(path, sizeof path, "%s/cam.axc", plain);
    axc_staged_file *s = (axc_staged_file *)&s; /* not NULL: the call must clear it */
    errno = 0;
    assert_err(axc_stage_file(&s, path, encoded, encoded_size), AXC_E_IO);
    assert_int_equal(errno, ENOTDIR);
    assert_null(s);
    /* the folder is made, then the temporary's name is too long for it */
    char name[251];
    memset(name, 'n', sizeof name - 1);
    name[sizeof name - 1] = '\0';
    snprintf(path, sizeof path, "%s/made/%s", dir, name);
    errno = 0;
    assert_err(axc_stage_file(&s, path, encoded, encoded_size), AXC_E_IO);
    assert_int_equal(errno, ENAMETOOLONG);
    assert_null(s);
    assert_int_equal(entries(dir), 1); /* plain only: made/ removed */
    assert_err(axc_stage_file(NULL, path, encoded, encoded_size), AXC_E_ARGUMENT);
    assert_err(axc_stage_file(&s, NULL, encoded, encoded_size), AXC_E_ARGUMENT);
}

/* A FIFO gets nothing when staged, the bytes at commit. */
static void test_fifo_staged_in_place(void **state)
{
    (void)state;
    char path[512];
    in_dir(path, sizeof path, "pipe");
    assert_int_equal(mkfifo(path, 0600), 0);
    const int reader = open(path, O_RDONLY | O_NONBLOCK);
    assert_true(reader >= 0);
    axc_staged_file *s;
    assert_ok(axc_stage_file(&s, path, encoded, encoded_size));
    assert_null(axc_staged_temp_path(s));
    unsigned char got[AXC_FILE_MAX_SIZE];
    assert_true(read(reader, got, sizeof got) <= 0); /* nothing yet */
    assert_int_equal(entries(dir), 1);
    assert_ok(axc_commit_file(s));
    const ssize_t n = read(reader, got, sizeof got);
    close(reader);
    assert_int_equal(n, encoded_size);
    assert_memory_equal(got, encoded, encoded_size);
    assert_int_equal(entries(dir), 1);
}

/* A commit that fails (the path became a folder after staging) removes the
   temporary and says why. */
static void test_failed_commit_removes_temporary(void **state)
{
    (void)state;
    char path[512], inner[600];
    in_dir(path, sizeof path, "cam.axc");
    axc_staged_file *s;
    assert_ok(axc_stage_file(&s, path, encoded, encoded_size));
    assert_int_equal(mkdir(path, 0700), 0);
    snprintf(inner, sizeof inner, "%s/x", path);
    put(inner, "x");
    errno = 0;
    assert_err(axc_commit_file(s), AXC_E_IO);
    assert_true(errno == EISDIR || errno == ENOTEMPTY || errno == EEXIST);
    assert_int_equal(entries(dir), 1);
    assert_int_equal(entries(path), 1);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup_teardown(test_fifo_written_in_place, setup, teardown),
        cmocka_unit_test_setup_teardown(test_symlink_followed, setup, teardown),
        cmocka_unit_test_setup_teardown(test_folder_refused, setup, teardown),
        cmocka_unit_test_setup_teardown(test_missing_folders_created, setup, teardown),
        cmocka_unit_test_setup_teardown(test_modes, setup, teardown),
        cmocka_unit_test_setup_teardown(test_errno_tells_the_cause, setup, teardown),
        cmocka_unit_test_setup_teardown(test_stage_then_commit, setup, teardown),
        cmocka_unit_test_setup_teardown(test_discard_leaves_nothing, setup, teardown),
        cmocka_unit_test_setup_teardown(test_failed_stage_leaves_nothing, setup, teardown),
        cmocka_unit_test_setup_teardown(test_fifo_staged_in_place, setup, teardown),
        cmocka_unit_test_setup_teardown(test_failed_commit_removes_temporary, setup, teardown),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
