/* fuzz_cli.c - the command line's option parser (tools/dvr_render.c,
   compiled here without its main), on an argv made of the input: the
   arguments are the input's NUL-separated strings. Parsing reads no file
   and renders nothing. It must end in 0 (go on), or 2 (bad usage) after one
   message; after 0 the options hold what the parser promises the rest of
   the program. Its messages and --help go to stderr and stdout (libFuzzer:
   -close_fd_mask=3 silences them; the replay keeps stdout quiet).
   FUZZ_COVERAGE: tools/dvr_render.c ^cli_(parse|opt_|apply|find_option|check_inputs|usage_error|choice_error|last_input|int_field) */
#define DVR_CLI_NO_MAIN
#include "tools/dvr_render.c"
#define FUZZ_REPLAY_QUIET_STDOUT     /* --help and --version, many times over */
#include "fuzz.h"

#define FUZZ_MAX_ARGS 64

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static cli_options o;        /* large (every input slot): not on the stack */
    char *text = (char *)malloc(size + 1), *argv[FUZZ_MAX_ARGS + 2];
    int argc = 0, stop = 0;
    (void)cli_run;               /* the rest of the program, not used here */
    (void)cli_state_free;
    FUZZ_ASSERT(text);
    memcpy(text, data, size);
    text[size] = '\0';
    argv[argc++] = (char *)"dvr";
    for (size_t at = 0; at < size && argc <= FUZZ_MAX_ARGS; at += strlen(text + at) + 1)
        argv[argc++] = text + at;
    argv[argc] = NULL;
    int rc = cli_parse_args(argc, argv, &o, &stop);
    FUZZ_ASSERT(rc == 0 || rc == CLI_EXIT_USAGE);
    if (rc == 0 && !stop) {
        FUZZ_ASSERT(o.width >= 1 && o.width <= CLI_MAX_SIZE);
        FUZZ_ASSERT(o.height >= 1 && o.height <= CLI_MAX_SIZE);
        FUZZ_ASSERT(o.threads >= 1 && o.threads <= CLI_MAX_THREADS);
        FUZZ_ASSERT(o.input_count >= 0 && o.input_count <= CLI_MAX_INPUTS);
        FUZZ_ASSERT(o.demo || o.xyz_path || o.input_count);
        FUZZ_ASSERT(o.out_path || o.rgba_path);
        FUZZ_ASSERT(!o.refine || o.preview);
        FUZZ_ASSERT(o.preview_mode == DVR_PREVIEW_MIXED || o.preview_mode == DVR_PREVIEW_MODELS);
        FUZZ_ASSERT(isfinite(o.view.scale) && isfinite(o.opacity));
        if (o.view.has_restrict_box)
            for (int k = 0; k < 3; k++)
                FUZZ_ASSERT(o.view.restrict_box[k] < o.view.restrict_box[k + 3]);
        if (o.has_range) FUZZ_ASSERT(o.range[0] < o.range[1]);
        for (int i = 0; i < o.input_count; i++) {
            FUZZ_ASSERT(o.inputs[i].path && o.inputs[i].path[0]);
            for (int c = 0; c < 4; c++)
                FUZZ_ASSERT(o.inputs[i].color[c] >= 0 && o.inputs[i].color[c] <= 1);
        }
    }
    free(text);
    return 0;
}
