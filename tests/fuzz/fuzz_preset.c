/* fuzz_preset.c - ParaView colour-map presets (JSON), dvr_io_preset_parse.

   The first byte chooses the options (a range to rescale onto or none, an opacity unit, a
   tolerance, a preset picked by name); the rest is the file. Checks on top of the sanitizers:
   a failure has a message and leaves the result all zero; a success gives at least one point,
   values that do not decrease (and lie in the range when one is given), colours in [0, 1], and
   tau finite, >= 0 and within the opacity clamp's -ln(1 - DVR_IO_PRESET_MAX_OPACITY) / U.
   FUZZ_COVERAGE: tools/dvr_io.h ^dvr_io_(_?preset|_pv_|_j) */
#define DVR_IMPLEMENTATION
#include "dvr.h"
#include "dvr_io.h"
#include "fuzz.h"

#include <math.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    dvr_io_preset_options o;
    dvr_io_preset p;
    dvr_error err;
    memset(&o, 0, sizeof o);
    unsigned c = size ? data[0] : 0;
    if (size) data++, size--;
    if (c & 1) o.range[0] = -2.5, o.range[1] = 7.0;
    if (c & 2) o.opacity_unit = (c & 4) ? 1e-3 : 40.0;
    if (c & 8) o.tolerance = 0.05;
    if (c & 16) o.name = "Cool to Warm";
    dvr_result r = dvr_io_preset_parse(data, size, "fuzz.json", &o, &p, &err);
    FUZZ_ASSERT_MESSAGE(r, err);
    if (r != DVR_OK) {
        FUZZ_ASSERT(p.points == NULL && p.point_count == 0);
        return 0;
    }
    double unit = o.opacity_unit > 0 ? o.opacity_unit : 1.0;
    double tau_max = -log1p(-DVR_IO_PRESET_MAX_OPACITY) / unit * (1 + 1e-9);
    FUZZ_ASSERT(p.points && p.point_count >= 1 && p.point_count <= DVR_IO_PRESET_MAX_POINTS);
    for (size_t i = 0; i < p.point_count; i++) {
        const dvr_tf_point *q = &p.points[i];
        FUZZ_ASSERT(isfinite(q->value) && isfinite(q->tau));
        FUZZ_ASSERT(q->r >= 0 && q->r <= 1 && q->g >= 0 && q->g <= 1 && q->b >= 0 && q->b <= 1);
        FUZZ_ASSERT(q->tau >= 0 && q->tau <= tau_max);
        FUZZ_ASSERT(i == 0 || q->value >= p.points[i - 1].value);
        if (c & 1) FUZZ_ASSERT(q->value >= o.range[0] - 1e-9 && q->value <= o.range[1] + 1e-9);
    }
    dvr_io_preset_free(&p);
    FUZZ_ASSERT(p.points == NULL && p.point_count == 0);
    return 0;
}
