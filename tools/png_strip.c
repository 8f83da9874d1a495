/* png_strip - PNG files side by side, into one PNG (for the README's in-situ picture).

       build/png_strip OUT.png IN1.png IN2.png ...

   The inputs must share their height. Uses stb_image and stb_image_write (libstb-dev). */
#define STB_IMAGE_IMPLEMENTATION
#define STBI_ONLY_PNG
#include "stb_image.h"
#define STB_IMAGE_WRITE_IMPLEMENTATION
#include "stb_image_write.h"
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

int main(int argc, char **argv)
{
    enum { MAX = 16 };
    unsigned char *in[MAX];
    int w[MAX], h = 0, total = 0, n = argc - 2;
    if (n < 1 || n > MAX) {
        fprintf(stderr, "usage: png_strip OUT.png IN.png ... (1 to %d inputs)\n", MAX);
        return 2;
    }
    for (int i = 0; i < n; i++) {
        int hi, c;
        in[i] = stbi_load(argv[i + 2], &w[i], &hi, &c, 3);
        if (!in[i] || (i && hi != h)) {
            fprintf(stderr, "png_strip: %s: %s\n", argv[i + 2], in[i] ? "a different height" : stbi_failure_reason());
            return 1;
        }
        h = hi;
        total += w[i];
    }
    unsigned char *out = (unsigned char *)malloc((size_t)total * h * 3);
    if (!out) return 1;
    for (int y = 0, x0 = 0; y < h; y++, x0 = 0)
        for (int i = 0; i < n; x0 += w[i], i++)
            memcpy(out + 3 * ((size_t)y * total + x0), in[i] + 3 * (size_t)y * w[i], 3 * (size_t)w[i]);
    if (!stbi_write_png(argv[1], total, h, 3, out, 3 * total)) {
        fprintf(stderr, "png_strip: cannot write %s\n", argv[1]);
        return 1;
    }
    return 0;
}
