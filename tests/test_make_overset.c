/* test_make_overset.c - the overset data generator (tools/make_overset.h),
   checked through dvr.h's Plot3D reader: each configuration is generated
   in-process into a temporary directory, read back with dvr_plot3d_read
   and compared with what was generated (captured per grid through
   mo_config.on_grid). Configurations: the shuttle preset (9 grids, 941,621
   points), the default-size layout, a small one with fringe points whose
   records are split into tiny Fortran subrecords. */
#define DVR_IMPLEMENTATION
#include "../dvr.h"
#include "../tools/dvr_io.h"
#include "test.h"
#include "../tools/make_overset.h"

#include <time.h>
#include <unistd.h>

/* What the generator produced, grid by grid. */
typedef struct capture {
    int *iblank[MO_GRID_COUNT];
    size_t n[MO_GRID_COUNT];
    double first[MO_GRID_COUNT][3], last[MO_GRID_COUNT][3];   /* coordinates */
    double q_last[MO_GRID_COUNT][5];
    double wall_mach_max;     /* fuselage grid, k = 0 (no-slip wall) */
    double cap_rho_max;       /* nose cap: the stagnation point */
    int failed;
} capture;

static void on_grid(void *user, int g, const mo_grid *gr)
{
    capture *c = (capture *)user;
    size_t v;
    int a;
    c->n[g] = gr->n;
    c->iblank[g] = (int *)malloc(sizeof(int) * gr->n);
    if (!c->iblank[g]) {
        c->failed = 1;
        return;
    }
    memcpy(c->iblank[g], gr->iblank, sizeof(int) * gr->n);
    c->first[g][0] = gr->x[0];
    c->first[g][1] = gr->y[0];
    c->first[g][2] = gr->z[0];
    c->last[g][0] = gr->x[gr->n - 1];
    c->last[g][1] = gr->y[gr->n - 1];
    c->last[g][2] = gr->z[gr->n - 1];
    for (a = 0; a < 5; a++) c->q_last[g][a] = gr->q[(size_t)a * gr->n + gr->n - 1];
    if (g == MO_FUSELAGE) {
        size_t wall = (size_t)gr->ni * gr->nj;
        for (v = 0; v < wall; v++) {
            double rho = gr->q[v], u = gr->q[gr->n + v] / rho, w = gr->q[2 * gr->n + v] / rho,
                   t = gr->q[3 * gr->n + v] / rho;
            double speed = sqrt(u * u + w * w + t * t);
            if (speed > c->wall_mach_max) c->wall_mach_max = speed;
        }
    }
    if (g == MO_NOSE_CAP)
        for (v = 0; v < gr->n; v++)
            if (gr->q[v] > c->cap_rho_max) c->cap_rho_max = gr->q[v];
}

static double fval(const dvr_plot3d_block *b, const void *arr, size_t i)
{
    return b->type == DVR_TYPE_FLOAT32 ? (double)((const float *)arr)[i] : ((const double *)arr)[i];
}

/* Cell-edge extremes of a block as read. */
static void block_edges(const dvr_plot3d_block *b, double *lo, double *hi)
{
    size_t ni = (size_t)b->ni, nj = (size_t)b->nj, nk = (size_t)b->nk, i, j, k;
    int a;
    for (k = 0; k < nk; k++)
        for (j = 0; j < nj; j++)
            for (i = 0; i < ni; i++) {
                size_t v = i + ni * (j + nj * k);
                for (a = 0; a < 3; a++) {
                    size_t w;
                    double dx, dy, dz, e;
                    if ((a == 0 && i + 1 >= ni) || (a == 1 && j + 1 >= nj) || (a == 2 && k + 1 >= nk))
                        continue;
                    w = a == 0 ? v + 1 : a == 1 ? v + ni : v + ni * nj;
                    dx = fval(b, b->x, w) - fval(b, b->x, v);
                    dy = fval(b, b->y, w) - fval(b, b->y, v);
                    dz = fval(b, b->z, w) - fval(b, b->z, v);
                    e = sqrt(dx * dx + dy * dy + dz * dz);
                    if (e < *lo) *lo = e;
                    if (e > *hi) *hi = e;
                }
            }
}

static int near_rel(double a, double b, double tol)
{
    return fabs(a - b) <= tol * (fabs(b) > 1 ? fabs(b) : 1);
}

/* Generates c into dir/name.{xyz,q}, reads it back and checks it. */
static void check_config(const char *dir, const char *name, mo_config *c, int shuttle)
{
    char xyz_path[512], q_path[512], msg[512];
    mo_stats stats[MO_GRID_COUNT];
    capture cap;
    dvr_plot3d *xyz = NULL, *q = NULL;
    dvr_error err;
    double lo = HUGE_VAL, hi = 0;
    size_t total = 0, total_holes = 0, fringe = 0;
    int g, ok;
    clock_t t0 = clock();

    memset(&cap, 0, sizeof cap);
    snprintf(xyz_path, sizeof xyz_path, "%s/%s.xyz", dir, name);
    snprintf(q_path, sizeof q_path, "%s/%s.q", dir, name);
    c->on_grid = on_grid;
    c->user = &cap;
    ok = mo_write(c, xyz_path, q_path, stats, msg, sizeof msg);
    CHECK_MSG(ok, "%s: %s", name, msg);
    CHECK(!cap.failed);
    if (!ok || cap.failed) goto done;
    fprintf(stderr, "%s: generated %lu points in %.2f s (cpu)\n", name,
            (unsigned long)mo_config_points(c), (double)(clock() - t0) / CLOCKS_PER_SEC);

    CHECK_MSG(dvr_plot3d_read(xyz_path, DVR_PLOT3D_XYZ, NULL, &xyz, &err) == DVR_OK, "%s: %s", name,
              err.message);
    CHECK_MSG(dvr_plot3d_read(q_path, DVR_PLOT3D_Q, NULL, &q, &err) == DVR_OK, "%s: %s", name,
              err.message);
    if (!xyz || !q) goto done;

    /* the files are what the brief says they are */
    CHECK(xyz->format.encoding == DVR_P3D_FORTRAN4);
    CHECK(!xyz->format.big_endian);
    CHECK(xyz->format.multi_grid);
    CHECK(xyz->format.precision == 4);
    CHECK(xyz->format.has_iblank);
    CHECK(xyz->format.trailing_zero_bytes == 0);
    CHECK(q->format.encoding == DVR_P3D_FORTRAN4 && q->format.precision == 4 && !q->format.overflow);
    CHECK_MSG(dvr_plot3d_match(xyz, q, &err) == DVR_OK, "%s: %s", name, err.message);
    CHECK(xyz->block_count == MO_GRID_COUNT);
    CHECK(q->block_count == MO_GRID_COUNT);
    if (xyz->block_count != MO_GRID_COUNT || q->block_count != MO_GRID_COUNT) goto done;

    for (g = 0; g < MO_GRID_COUNT; g++) {
        const dvr_plot3d_block *b = &xyz->blocks[g], *qb = &q->blocks[g];
        size_t n = b->point_count, v, holes = 0, bad_rho = 0, bad_p = 0, bad_m = 0, diff = 0;
        double glo = HUGE_VAL, ghi = 0, *rho, *p, *mach;
        int a;

        CHECK_MSG(b->ni == c->dims[g].ni && b->nj == c->dims[g].nj && b->nk == c->dims[g].nk,
                  "%s grid %d: %dx%dx%d read, %dx%dx%d generated", name, g + 1, b->ni, b->nj, b->nk,
                  c->dims[g].ni, c->dims[g].nj, c->dims[g].nk);
        CHECK(n == cap.n[g] && n == stats[g].points);
        CHECK(b->iblank != NULL);
        if (n != cap.n[g] || !b->iblank) continue;
        total += n;

        /* IBLANK exactly as generated */
        for (v = 0; v < n; v++) {
            if (b->iblank[v] != cap.iblank[g][v]) diff++;
            if (b->iblank[v] == 0) holes++;
            if (b->iblank[v] < 0) fringe++;
        }
        CHECK_MSG(diff == 0, "%s grid %d (%s): %lu IBLANK values differ", name, g + 1,
                  mo_grid_name(g), (unsigned long)diff);
        CHECK(holes == stats[g].holes);
        total_holes += holes;
        /* grids that cut or are cut by a solid have holes; the nose cap
           lies wholly outside the body */
        if (g == MO_NOSE_CAP) CHECK(holes == 0);
        else if (g <= MO_BG_NEAR)
            CHECK_MSG(holes > 0 && holes < n / 2, "%s grid %d (%s): %lu holes of %lu", name, g + 1,
                      mo_grid_name(g), (unsigned long)holes, (unsigned long)n);

        /* coordinates as generated (float) */
        for (a = 0; a < 3; a++) {
            const void *arr = a == 0 ? b->x : a == 1 ? b->y : b->z;
            CHECK(near_rel(fval(b, arr, 0), cap.first[g][a], 1e-6));
            CHECK(near_rel(fval(b, arr, n - 1), cap.last[g][a], 1e-6));
        }
        block_edges(b, &glo, &ghi);
        CHECK(near_rel(glo, stats[g].min_edge, 1e-2) && near_rel(ghi, stats[g].max_edge, 1e-3));
        if (glo < lo) lo = glo;
        if (ghi > hi) hi = ghi;

        /* the Q block: free-stream values, the variables as generated */
        CHECK(qb->nq == 5);
        CHECK_NEAR(qb->fsmach, MO_MACH, 1e-6);
        CHECK_NEAR(qb->alpha, MO_ALPHA_DEG, 1e-6);
        CHECK_NEAR(qb->re, MO_RE, 1.0);
        CHECK_NEAR(qb->time, 0.0, 0.0);
        for (a = 0; a < 5; a++)
            CHECK(near_rel(fval(qb, qb->q, (size_t)a * n + n - 1), cap.q_last[g][a], 1e-6));

        /* dvr's derived functions: positive, finite, sensible */
        rho = (double *)malloc(sizeof(double) * n);
        p = (double *)malloc(sizeof(double) * n);
        mach = (double *)malloc(sizeof(double) * n);
        CHECK(rho && p && mach);
        if (rho && p && mach
            && dvr_plot3d_derive(q, g, DVR_P3D_DENSITY, 0, DVR_TYPE_FLOAT64, rho, &err) == DVR_OK
            && dvr_plot3d_derive(q, g, DVR_P3D_PRESSURE, 0, DVR_TYPE_FLOAT64, p, &err) == DVR_OK
            && dvr_plot3d_derive(q, g, DVR_P3D_MACH, 0, DVR_TYPE_FLOAT64, mach, &err) == DVR_OK) {
            for (v = 0; v < n; v++) {
                if (!(isfinite(rho[v]) && rho[v] > 0.5 && rho[v] < 1.4)) bad_rho++;
                if (!(isfinite(p[v]) && p[v] > 0.2 && p[v] < 1.2)) bad_p++;
                if (!(isfinite(mach[v]) && mach[v] >= 0 && mach[v] < 1.3)) bad_m++;
            }
            CHECK_MSG(bad_rho == 0, "%s grid %d: %lu densities out of (0.5, 1.4) or not finite",
                      name, g + 1, (unsigned long)bad_rho);
            CHECK_MSG(bad_p == 0, "%s grid %d: %lu pressures out of (0.2, 1.2)", name, g + 1,
                      (unsigned long)bad_p);
            CHECK_MSG(bad_m == 0, "%s grid %d: %lu Mach numbers out of [0, 1.3)", name, g + 1,
                      (unsigned long)bad_m);
            if (g == MO_BG_FAR) {
                /* the far field is the free stream: the 8 corners */
                int corner;
                for (corner = 0; corner < 8; corner++) {
                    size_t i = corner & 1 ? (size_t)b->ni - 1 : 0, j = corner & 2 ? (size_t)b->nj - 1 : 0,
                           k = corner & 4 ? (size_t)b->nk - 1 : 0;
                    size_t w = i + (size_t)b->ni * (j + (size_t)b->nj * k);
                    CHECK_NEAR(rho[w], 1.0, 2e-3);
                    CHECK_NEAR(p[w], 1.0 / MO_GAMMA, 2e-3);
                    CHECK_NEAR(mach[w], MO_MACH, 2e-3);
                }
            }
        } else {
            CHECK_MSG(0, "%s grid %d: derive: %s", name, g + 1, err.message);
        }
        free(rho);
        free(p);
        free(mach);
    }

    /* structure near the body: a stagnation point at the nose (rho0 =
       (1 + 0.2 M^2)^2.5 = 1.351), no slip at the fuselage wall */
    CHECK_MSG(cap.cap_rho_max > 1.30 && cap.cap_rho_max < 1.36, "%s: nose cap density max %g", name,
              cap.cap_rho_max);
    CHECK_MSG(cap.wall_mach_max < 1e-9, "%s: fuselage wall speed %g", name, cap.wall_mach_max);

    CHECK(total == mo_config_points(c));
    if (shuttle) CHECK_MSG(total >= 930000 && total <= 950000, "shuttle: %lu points", (unsigned long)total);
    CHECK_MSG(hi / lo >= 1e4, "%s: cell edges %g..%g, ratio %g", name, lo, hi, hi / lo);
    CHECK_MSG(lo <= 1e-4 * 1.0 && lo > 0, "%s: smallest edge %g (body length 1)", name, lo);
    CHECK(total_holes > 0);
    if (c->fringe) CHECK(fringe > 0);
    else CHECK(fringe == 0);
    fprintf(stderr, "%s: %lu points, %lu holes, %lu fringe, cell edges %.3g..%.3g (ratio %.3g)\n",
            name, (unsigned long)total, (unsigned long)total_holes, (unsigned long)fringe, lo, hi,
            hi / lo);

    /* dvr takes it as a scene: every cell valid, holes from IBLANK */
    {
        dvr_grid grids[MO_GRID_COUNT];
        float *scal[MO_GRID_COUNT];
        dvr_scene_desc desc;
        dvr_scene *scene = NULL;
        int all = 1;
        memset(grids, 0, sizeof grids);
        memset(scal, 0, sizeof scal);
        for (g = 0; g < MO_GRID_COUNT; g++) {
            const dvr_plot3d_block *b = &xyz->blocks[g];
            scal[g] = (float *)malloc(sizeof(float) * b->point_count);
            if (!scal[g] || dvr_plot3d_derive(q, g, DVR_P3D_DENSITY, 0, DVR_TYPE_FLOAT32, scal[g], &err)
                            != DVR_OK
                || dvr_plot3d_grid(xyz, g, scal[g], DVR_TYPE_FLOAT32, &grids[g], &err) != DVR_OK) {
                all = 0;
                break;
            }
        }
        CHECK(all);
        memset(&desc, 0, sizeof desc);
        desc.grids = grids;
        desc.grid_count = MO_GRID_COUNT;
        if (all) {
            CHECK_MSG(dvr_scene_create(&desc, &scene, &err) == DVR_OK, "%s: scene: %s", name, err.message);
            if (scene) {
                dvr_scene_info in;
                dvr_scene_get_info(scene, &in);
                CHECK(in.vertex_count == total);
                CHECK(in.invalid_cell_count == 0);
                CHECK(in.hole_cell_count > 0);
                CHECK(in.scalar_range[0] > 0.6 && in.scalar_range[1] < 1.36);
                dvr_scene_destroy(scene);
            }
        }
        for (g = 0; g < MO_GRID_COUNT; g++) free(scal[g]);
    }

done:
    dvr_plot3d_free(xyz);
    dvr_plot3d_free(q);
    for (g = 0; g < MO_GRID_COUNT; g++) free(cap.iblank[g]);
    remove(xyz_path);
    remove(q_path);
}

/* The analytic pieces on their own. */
static void check_model(void)
{
    mo_flow *f = (mo_flow *)malloc(sizeof *f);
    double P[3], qv[5], m;
    CHECK(f != NULL);
    if (!f) return;
    mo_flow_init(f);
    /* solids */
    CHECK(mo_inside_solid(0.5, 0, 0));               /* fuselage axis */
    CHECK(!mo_inside_solid(-0.001, 0, 0));           /* ahead of the nose tip */
    CHECK(!mo_inside_solid(1.001, 0, 0));            /* behind the base */
    CHECK(mo_inside_solid(0.75, 0.25, MO_W_Z0 + MO_W_DIHEDRAL * 0.22 + 0.002)); /* wing */
    CHECK(!mo_inside_solid(0.75, 0.25, 0.05));
    CHECK(mo_inside_solid(0.85, 0, 0.15));            /* fin */
    CHECK(!mo_inside_solid(0.85, 0.02, 0.15));
    /* the nose: a stagnation point just ahead of the tip (the wing's
       upwash moves it a little) */
    P[0] = -1e-4;
    P[1] = P[2] = 0;
    m = mo_flow_state(f, P, qv);
    CHECK_MSG(m < 0.1 && qv[0] > 1.3, "nose Mach %g, density %g", m, qv[0]);
    /* the far field */
    P[0] = -50;
    m = mo_flow_state(f, P, qv);
    CHECK_NEAR(m, MO_MACH, 1e-3);
    CHECK_NEAR(qv[0], 1.0, 1e-3);
    /* lift: the upper surface is faster than the lower one at mid-span */
    {
        double xle, c, zw, mu, ml;
        mo_wing_station(0.2, &xle, &c, &zw);
        P[0] = xle + 0.3 * c;
        P[1] = 0.2;
        P[2] = zw + 0.2 * c;
        mu = mo_flow_state(f, P, qv);
        P[2] = zw - 0.2 * c;
        ml = mo_flow_state(f, P, qv);
        CHECK_MSG(mu > ml + 0.02, "upper Mach %g, lower %g", mu, ml);
    }
    /* the tip vortex: a density dip in its core, a chord behind the wing */
    {
        double core, side;
        P[0] = MO_W_XTE + 0.5 + 0.3;
        P[1] = MO_PI / 4 * MO_W_HALFSPAN;
        P[2] = MO_W_Z0 + MO_W_DIHEDRAL * 0.8 * MO_W_HALFSPAN + 0.8 * tan(MO_ALPHA_DEG * MO_PI / 180);
        mo_flow_state(f, P, qv);
        core = qv[0];
        P[1] += 0.1;
        mo_flow_state(f, P, qv);
        side = qv[0];
        CHECK_MSG(core < side - 0.01, "vortex core density %g, beside it %g", core, side);
    }
    free(f);
}

/* The checks on files written to a temporary directory (the SKIP count
   when there is none). */
#define N_FILE_CHECKS 878

int main(void)
{
    char dir[] = "/tmp/test_make_overset_XXXXXX";
    mo_config c;
    size_t n;
    int t0;

    check_model();

    /* --points scaling */
    mo_config_scaled(&c, 100000);
    n = mo_config_points(&c);
    CHECK_MSG(n > 85000 && n < 115000, "default: %lu points", (unsigned long)n);
    mo_config_scaled(&c, 1000);
    CHECK(mo_config_points(&c) >= 1000 / 2);
    mo_config_shuttle(&c);
    CHECK(mo_config_points(&c) == 941621);

    if (!mkdtemp(dir)) {
        SKIP(N_FILE_CHECKS, "mkdtemp failed: no temporary directory");
        return test_summary();
    }
    t0 = test_checks();
    mo_config_shuttle(&c);
    check_config(dir, "shuttle", &c, 1);
    mo_config_scaled(&c, 100000);
    check_config(dir, "default", &c, 0);
    mo_config_scaled(&c, 20000);
    c.fringe = 1;
    c.max_subrecord = 1000;     /* every block record split into gfortran subrecords */
    check_config(dir, "small-fringe-subrecords", &c, 0);
    rmdir(dir);
    CHECKS_RAN(t0, N_FILE_CHECKS, "the files written and read back");
    return test_summary();
}
