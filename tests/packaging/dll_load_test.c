/* Loads mien.dll at run time and drives it through its C ABI, the way the add-on does with
 * ctypes on Windows: LoadLibrary, GetProcAddress, no import library and no header-declared
 * linkage. Run under wine by ctest (tests/packaging/CMakeLists.txt).
 *
 *   mien_dll_load_test MIEN_DLL REQUIREMENTS_TOML
 *
 * Creates a model with one channel of three keys, loads the requirement file (jawOpen <= 0.8),
 * drags the middle key up to 1.0 and checks that the drag stops at 0.8 and that the committed
 * model holds it. Exit status 0 on success, 1 with a message naming the failed step. */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>
#include <windows.h>

#include "mien/mien.h"

static int passed = 0, failures = 0;

static void expect(int ok, const char *what) {
    printf("%s %s\n", ok ? "ok  " : "FAIL", what);
    if (ok) passed++; else failures++;
}

static HMODULE dll;

static FARPROC entry(const char *name) {
    FARPROC p = GetProcAddress(dll, name);
    if (!p) {
        fprintf(stderr, "FAIL mien.dll does not export %s (GetProcAddress error %lu)\n", name,
                (unsigned long)GetLastError());
        ExitProcess(1);
    }
    return p;
}

/* One pointer type per entry point used, from mien.h's declarations. */
#define ENTRY(name) ((__typeof__(&name))entry(#name))

int main(int argc, char **argv) {
    if (argc != 3) {
        fprintf(stderr, "usage: %s MIEN_DLL REQUIREMENTS_TOML\n", argv[0]);
        return 2;
    }
    dll = LoadLibraryA(argv[1]);
    if (!dll) {
        fprintf(stderr, "FAIL LoadLibrary(%s): error %lu\n", argv[1], (unsigned long)GetLastError());
        return 1;
    }

    uint32_t abi = ENTRY(mien_abi_version)();
    expect(abi == MIEN_ABI_VERSION, "mien_abi_version matches mien.h");
    printf("     libmien %s, ABI %u\n", ENTRY(mien_version_string)(), (unsigned)abi);

    mien_model_options options;
    ENTRY(mien_model_options_default)(&options);
    mien_model *model = NULL;
    expect(ENTRY(mien_model_create)(&options, &model) == MIEN_OK && model, "mien_model_create");
    if (!model) return 1;

    mien_channel_id jaw = -1;
    expect(ENTRY(mien_channel_add)(model, "jawOpen", 0.0, 1.0, 0.0, &jaw) == MIEN_OK,
           "mien_channel_add jawOpen");
    const double times[3] = {0.0, 10.0, 20.0};
    const double values[3] = {0.0, 0.5, 0.0};
    mien_cp_id ids[3] = {0, 0, 0};
    expect(ENTRY(mien_channel_set_cps)(model, jaw, times, values, 3, ids) == MIEN_OK,
           "mien_channel_set_cps: three keys");

    /* A bad path is refused with a message naming it, and changes nothing. */
    const char *missing = "no-such-requirements.toml";
    int status = ENTRY(mien_requirements_load_file)(model, missing);
    const char *message = ENTRY(mien_last_error)();
    expect(status != MIEN_OK && strstr(message, missing) != NULL,
           "a missing requirement file is refused, the message names it");

    status = ENTRY(mien_requirements_load_file)(model, argv[2]);
    if (status != MIEN_OK) printf("     %s\n", ENTRY(mien_last_error)());
    expect(status == MIEN_OK, "mien_requirements_load_file");
    expect(ENTRY(mien_model_propagate)(model) == MIEN_OK, "mien_model_propagate");

    mien_blocking_policy policy = {MIEN_BLOCK_LOCAL, 30.0};
    mien_edit *edit = NULL;
    expect(ENTRY(mien_drag_begin)(model, &ids[1], 1, &policy, &edit) == MIEN_OK && edit,
           "mien_drag_begin on the middle key");
    if (!edit) return 1;
    double tmin, tmax, vmin, vmax;
    expect(ENTRY(mien_drag_feasible)(edit, &tmin, &tmax, &vmin, &vmax, 1) == MIEN_OK &&
               fabs(vmax - 0.8) < 1e-9,
           "mien_drag_feasible: the value may go up to 0.8");
    const double to_time = 10.0, to_value = 1.0;
    double reached = -1.0;
    expect(ENTRY(mien_drag_update)(edit, &to_time, &to_value, 1, MIEN_DRAG_STOP_AT_BOUNDARY,
                                   &reached) == MIEN_OK,
           "mien_drag_update towards 1.0");
    /* Each key stops at the edge of its own band, so the clamped move is made all the way. */
    expect(reached == 1.0, "mien_drag_update reached the clamped target");
    expect(ENTRY(mien_edit_commit)(edit) == MIEN_OK, "mien_edit_commit");

    double got_times[3], got_values[3];
    expect(ENTRY(mien_channel_get_cps)(model, jaw, NULL, got_times, got_values, 3) == MIEN_OK,
           "mien_channel_get_cps");
    printf("     middle key after the drag: frame %g, value %g\n", got_times[1], got_values[1]);
    expect(fabs(got_values[1] - 0.8) < 1e-9 && got_times[1] == 10.0,
           "the middle key stopped at the limit, 0.8, at frame 10");
    expect(got_values[0] == 0.0 && got_values[2] == 0.0, "the other keys stayed");

    ENTRY(mien_model_destroy)(model);
    FreeLibrary(dll);
    printf("%d passed, %d failed\n", passed, failures);
    return failures ? 1 : 0;
}
