/* The inner loop of the 2D paint model (iriscompile/composite.py), compiled.
 *
 * `composite.composite_fast` calls ic_composite_rows() through ctypes (iriscompile/kernel.py) on
 * bands of rows, one Python thread per core; ctypes releases the GIL for the call. It computes
 * what `composite.composite` computes with numpy (to float rounding; tests/test_workflow.py):
 *
 *   for each layer i, from the top down, with opacity a_i (its maps sampled bilinearly, turned
 *   about the axis, combined as 1-(1-a)(1-b), times its opacity and the iris ring):
 *     C += T a_i c_i S            equation (1): the layer's paint, lit by what reached it
 *     S *= s(a_i, c_i)            equation (2) for the light going on down
 *     T *= 1 - a_i                what the camera still sees through
 *   and under the last layer the opaque base adds T base S.
 *
 *   s(a, c) = (1 - a) (1 - ramp (1 - c)),  ramp = min(1, a / paint_threshold)
 *
 * With a parallax (an oblique depth group, parallax.py; composite.composite's `parallax`), layer i
 * is read where the camera meets it: at (sx, sy) + lift_i (fx, fy), cut at the pupil edge moved by
 * -lift_i fr; the light reaching it there is S = the product of s(a_j, c_j) of the layers above,
 * each read where that light crossed it: + (lift_j - lift_i) (light_x, light_y) (or at that same
 * place, the light down the axis, without them), and the base the same with base_lift. That is n^2 / 2 lookups for n layers; `light` is then left at 1 (the group's shadow
 * copy is the axial composite's).
 *
 * Why C: numpy needs ~45 passes over memory per layer (sampling and the three channels), and
 * 1024 px x 50 layers took ~0.6 s on two cores; here a tile's state stays in the L1 cache, the
 * compiler turns the lookups into vector gathers, and the same work takes ~0.15 s (bench/run.py).
 *
 * Nothing here allocates, and nothing is shared between calls but read-only inputs.
 */
#include <math.h>

#define IC_ABI 7

typedef struct {
    const float *values;        /* (h + 4) x (w + 4): the map, row 0 at the top (image order),
                                   framed by 2 texels of 0 on every side */
    int w, h;                   /* the map's own size */
    double cos_t, sin_t;        /* the map's turn about the axis (POV-Ray's rotate z*deg) */
} ic_map;

typedef struct {
    int first_map, n_maps;      /* the layer's maps: maps[first_map .. first_map + n_maps) */
    double opacity;
    double colour[3];
    double r_lo, r_hi;          /* mm: outside these radii every map is exactly 0 */
    double lift;                /* mm in front of the group's cone (with a parallax) */
    double colour2[3];          /* the second set's colour (ic_scene.sets == 2) */
} ic_layer;

typedef struct {
    int size;                   /* the grid: size x size pixels spanning the iris disc */
    double radius;              /* the disc's radius, mm */
    int clip_to_ring;           /* cut at the root too (a 2D image); the pupil is always cut */
    int with_top;               /* the limbus and the pupil margin above the layers (flatten) */
    double limbus_r0, limbus_r1, limbus_colour[3];
    double margin_width;        /* mm: the softened margin, from the pupil's edge outwards */
    int with_base;
    int base_map;               /* index into maps */
    double base_under[3], base_colour[3];
    double paint_threshold;
    /* size x size, row 0 at the top (composite.grid, from dilation.py): where each pixel reads the
     * painting (mm), and the pupil margin's distance from the axis in its direction (mm) */
    const float *sample_x, *sample_y, *edge;
    /* size x size, or all NULL: the parallax (mm per mm of lift: where the painting is read, and
     * radially where a layer's pupil edge shows), and the base's lift */
    const float *shift_x, *shift_y, *shift_r;
    double base_lift;
    /* size x size, or all NULL (the light straight down the axis): the light's way down, as the
     * shift (the light reaching layer i crossed layer j at + (lift_j - lift_i) (light_x, light_y)) */
    const float *light_x, *light_y, *light_r;
    /* 1, or 2: a second set of colours (ic_layer.colour2, base_under2, base_colour2) composited
     * in the same pass over the maps, into colour2 and light2: the same layers, maps and places,
     * so the same alphas and transmit (a NIR scene is its RGB scene with grey colours). Each set's
     * arithmetic is the one set's, operation for operation: the same bits as a call of its own. */
    int sets;
    double base_under2[3], base_colour2[3];
} ic_scene;

int ic_abi(void) { return IC_ABI; }

static inline double clamp01(double v) { return v < 0.0 ? 0.0 : (v > 1.0 ? 1.0 : v); }

/* A tile of pixels, composited layer by layer: its state stays in the L1 cache, and each layer's
 * map is read over one small (turned) patch. Going pixel by pixel through all the layers instead
 * reads 50 maps at scattered places for every pixel, and ran 2x slower. (Prefetching each next
 * layer's patch by hand was tried too: no measurable gain, so it is not here.) */
#define TILE_ROWS 32
#define TILE_COLS 32
#define TILE (TILE_ROWS * TILE_COLS)

typedef struct {
    int n;                                   /* pixels in use */
    float x[TILE], y[TILE];                  /* mm: where the pixel reads the painting */
    double r[TILE];                          /* mm: the pixel's own distance from the axis */
    float edge[TILE];                        /* mm: the pupil's edge in the pixel's direction */
    float inside[TILE];
    float colour[2][3][TILE], light[2][3][TILE], transmit[TILE];   /* [set][channel] */
    float alpha[TILE];
    double r_min, r_max;                     /* the tile's radii where it reads the painting */
    float fx[TILE], fy[TILE], fr[TILE];      /* the parallax at each pixel (when there is one) */
    float seen_x[TILE], seen_y[TILE], seen_inside[TILE];   /* where the current layer is met */
    float gx[TILE], gy[TILE], gr[TILE];      /* the light's way down (when given) */
    double g_max;                            /* the largest |(gx, gy)| of the tile */
    float lit_x[TILE], lit_y[TILE], lit_inside[TILE];      /* where its light crossed a layer above */
    float seen_r[TILE];                      /* the pupil edge test's radius where it is met */
} tile;

/* Equations (1) and (2) for one set of colours; the transmit is left to paint_tile (both sets
 * read it as it was above this layer). */
static inline void paint_set(tile *t, int s, const double c[3], float gain) {
    float c0 = (float)c[0], c1 = (float)c[1], c2 = (float)c[2];
    float *restrict col0 = t->colour[s][0], *restrict col1 = t->colour[s][1], *restrict col2 = t->colour[s][2];
    float *restrict li0 = t->light[s][0], *restrict li1 = t->light[s][1], *restrict li2 = t->light[s][2];
    for (int p = 0; p < t->n; p++) {
        float a = t->alpha[p];               /* where a = 0 all this changes nothing, exactly */
        float ta = t->transmit[p] * a;
        float one_minus = 1.0f - a;
        float ramp = a * gain;
        if (ramp > 1.0f) ramp = 1.0f;
        ramp *= one_minus;                    /* (1 - a) ramp */
        col0[p] += ta * c0 * li0[p];
        col1[p] += ta * c1 * li1[p];
        col2[p] += ta * c2 * li2[p];
        li0[p] *= one_minus - ramp * (1.0f - c0);
        li1[p] *= one_minus - ramp * (1.0f - c1);
        li2[p] *= one_minus - ramp * (1.0f - c2);
    }
}

static inline void paint_tile(tile *t, const double c[3], const double c2[3], int sets, float gain) {
    paint_set(t, 0, c, gain);
    if (sets > 1)
        paint_set(t, 1, c2, gain);
    for (int p = 0; p < t->n; p++)
        t->transmit[p] *= 1.0f - t->alpha[p];
}

/* composite.sample_mask at every pixel of the tile, into out: bilinear, 0 outside the map.
 * Branch-free, so that the compiler turns it into vector gathers: every index is clamped into the
 * frame of zeros, where a lookup beyond the map reads 0. */
static void sample_at(int n, const float *restrict xs, const float *restrict ys, const ic_map *m, double radius,
                      float *restrict out) {
    const int w = m->w, h = m->h, stride = m->w + 4;
    /* image_pattern: u = x / 2R + 0.5 from the left, v = y / 2R + 0.5 from the bottom row;
     * fx = xr w / 2R + w/2 - 0.5, fy = -yr h / 2R + h/2 - 0.5, and + 2 for the frame */
    const float axx = (float)(m->cos_t * w / (2.0 * radius)), axy = (float)(m->sin_t * w / (2.0 * radius));
    const float ayx = (float)(m->sin_t * h / (2.0 * radius)), ayy = (float)(-m->cos_t * h / (2.0 * radius));
    const float bx = (float)(0.5 * w + 1.5), by = (float)(0.5 * h + 1.5);
    const float *restrict v = m->values;
    for (int p = 0; p < n; p++) {
        float fx = axx * xs[p] + axy * ys[p] + bx;
        float fy = ayx * xs[p] + ayy * ys[p] + by;
        float x0 = floorf(fx), y0 = floorf(fy);
        float ax = fx - x0, ay = fy - y0;
        int xi = (int)x0, yi = (int)y0;
        xi = xi < 0 ? 0 : (xi > w + 2 ? w + 2 : xi);
        yi = yi < 0 ? 0 : (yi > h + 2 ? h + 2 : yi);
        int i = yi * stride + xi;
        float t00 = v[i], t01 = v[i + 1], t10 = v[i + stride], t11 = v[i + stride + 1];
        float top = t00 + (t01 - t00) * ax;
        float bottom = t10 + (t11 - t10) * ax;
        out[p] = top + (bottom - top) * ay;
    }
}

static void sample_tile(const tile *t, const ic_map *m, double radius, float *restrict out) {
    sample_at(t->n, t->x, t->y, m, radius, out);
}

/* A layer's opacity at (xs, ys): its maps combined as 1-(1-a)(1-b), times its opacity and `inside`. */
static void layer_alpha_at(const tile *t, const ic_layer *L, const ic_map *maps, double R, const float *xs,
                           const float *ys, const float *inside, float *restrict out, float *restrict other) {
    const ic_map *m = &maps[L->first_map];
    sample_at(t->n, xs, ys, m, R, out);
    for (int k = 1; k < L->n_maps; k++) {
        sample_at(t->n, xs, ys, m + k, R, other);
        for (int p = 0; p < t->n; p++)
            out[p] = 1.0f - (1.0f - out[p]) * (1.0f - other[p]);
    }
    float opacity = (float)L->opacity;
    for (int p = 0; p < t->n; p++)
        out[p] = out[p] * opacity * inside[p];
}

/* Where the camera meets a layer `lift` mm in front of the cone: seen_x, seen_y, seen_inside, and
 * the radii it reads there (for the layers' r_lo, r_hi). */
static void seen_tile(tile *t, double lift, double step, int clip_to_ring, double R, double *r_min, double *r_max) {
    float l = (float)lift;
    *r_min = 1e300; *r_max = 0.0;
    for (int p = 0; p < t->n; p++) {
        t->seen_x[p] = t->x[p] + l * t->fx[p];
        t->seen_y[p] = t->y[p] + l * t->fy[p];
        double sr = sqrt((double)t->seen_x[p] * t->seen_x[p] + (double)t->seen_y[p] * t->seen_y[p]);
        if (sr < *r_min) *r_min = sr;
        if (sr > *r_max) *r_max = sr;
        t->seen_r[p] = (float)(t->r[p] + l * t->fr[p]);
        t->seen_inside[p] = (float)(clamp01((t->seen_r[p] - t->edge[p]) / step + 0.5)
                                    * (clip_to_ring ? clamp01((R - t->r[p]) / step + 0.5) : 1.0));
    }
}

/* Equation (2) alone for one set: the light a layer of alpha t->alpha passes down. */
static inline void shadow_set(tile *t, int s, const double c[3], float gain) {
    float c0 = (float)c[0], c1 = (float)c[1], c2 = (float)c[2];
    float *restrict li0 = t->light[s][0], *restrict li1 = t->light[s][1], *restrict li2 = t->light[s][2];
    for (int p = 0; p < t->n; p++) {
        float a = t->alpha[p], one_minus = 1.0f - a, ramp = a * gain;
        if (ramp > 1.0f) ramp = 1.0f;
        ramp *= one_minus;
        li0[p] *= one_minus - ramp * (1.0f - c0);
        li1[p] *= one_minus - ramp * (1.0f - c1);
        li2[p] *= one_minus - ramp * (1.0f - c2);
    }
}

/* Equation (1) alone for one set (the transmit is the caller's to update). */
static inline void seen_set(tile *t, int s, const double c[3]) {
    float c0 = (float)c[0], c1 = (float)c[1], c2 = (float)c[2];
    float *restrict col0 = t->colour[s][0], *restrict col1 = t->colour[s][1], *restrict col2 = t->colour[s][2];
    const float *restrict li0 = t->light[s][0], *restrict li1 = t->light[s][1], *restrict li2 = t->light[s][2];
    for (int p = 0; p < t->n; p++) {
        float ta = t->transmit[p] * t->alpha[p];
        col0[p] += ta * c0 * li0[p];
        col1[p] += ta * c1 * li1[p];
        col2[p] += ta * c2 * li2[p];
    }
}

/* The opaque base for one set, `cover` its coverage and `d` its map at each pixel (the transmit
 * is the caller's to update). */
static inline void base_set(tile *t, int s, const double under_c[3], const double colour_c[3],
                            const float *restrict d, const float *restrict cover) {
    for (int p = 0; p < t->n; p++) {
        float ti = t->transmit[p] * cover[p];
        for (int k = 0; k < 3; k++) {
            float under = (float)under_c[k];
            float base = under + d[p] * ((float)colour_c[k] - under);
            t->colour[s][k][p] += ti * base * t->light[s][k][p];
        }
    }
}

static inline void lights_to_one(tile *t, int sets) {
    for (int s = 0; s < sets; s++)
        for (int k = 0; k < 3; k++)
            for (int p = 0; p < t->n; p++) t->light[s][k][p] = 1.0f;
}

/* The tile composited with the parallax (see the top of this file). */
static void parallax_tile(tile *t, const ic_scene *s, const ic_map *maps, const ic_layer *layers, int n_layers,
                          double step, float gain, float *restrict other) {
    const double R = s->radius;
    const int sets = s->sets;
    int n_all = n_layers + (s->with_base ? 1 : 0);
    for (int i = 0; i < n_all; i++) {
        int is_base = i == n_layers;
        double r_min, r_max;
        seen_tile(t, is_base ? s->base_lift : layers[i].lift, step, s->clip_to_ring, R, &r_min, &r_max);
        lights_to_one(t, sets);
        double lift_i = is_base ? s->base_lift : layers[i].lift;
        for (int j = 0; j < i; j++) {              /* the light's way down to this place */
            const ic_layer *A = &layers[j];
            const float *lx = t->seen_x, *ly = t->seen_y, *lin = t->seen_inside;
            double lo = r_min, hi = r_max;
            if (s->light_x) {
                float rise = (float)(A->lift - lift_i);
                /* Where the light crossed layer j lies within |rise| g_max of where the camera met
                 * layer i (the triangle inequality; widened for float rounding): a layer whose maps
                 * are 0 all over that reach changes nothing (s(0, c) is exactly 1), and is passed
                 * over before any pixel's place is worked out. This is no test that the exact radii
                 * would pass and this fails, only a cheaper one first: the same bits either way. */
                double reach = fabs((double)rise) * t->g_max * (1.0 + 1e-5) + 1e-6;
                if (r_max + reach < A->r_lo || r_min - reach > A->r_hi)
                    continue;
                lo = r_min - reach; hi = r_max + reach;
                for (int p = 0; p < t->n; p++) {
                    t->lit_x[p] = t->seen_x[p] + rise * t->gx[p];
                    t->lit_y[p] = t->seen_y[p] + rise * t->gy[p];
                    t->lit_inside[p] = (float)(clamp01((t->seen_r[p] + rise * t->gr[p] - t->edge[p]) / step + 0.5)
                                               * (s->clip_to_ring ? clamp01((R - t->r[p]) / step + 0.5) : 1.0));
                }
                lx = t->lit_x; ly = t->lit_y; lin = t->lit_inside;
            }
            if (hi < A->r_lo || lo > A->r_hi)
                continue;
            layer_alpha_at(t, A, maps, R, lx, ly, lin, t->alpha, other);
            shadow_set(t, 0, A->colour, gain);
            if (sets > 1)
                shadow_set(t, 1, A->colour2, gain);
        }
        if (!is_base) {
            const ic_layer *L = &layers[i];
            if (r_max < L->r_lo || r_min > L->r_hi)
                continue;
            layer_alpha_at(t, L, maps, R, t->seen_x, t->seen_y, t->seen_inside, t->alpha, other);
            seen_set(t, 0, L->colour);
            if (sets > 1)
                seen_set(t, 1, L->colour2);
            for (int p = 0; p < t->n; p++)
                t->transmit[p] *= 1.0f - t->alpha[p];
        } else {
            sample_at(t->n, t->seen_x, t->seen_y, &maps[s->base_map], R, other);
            base_set(t, 0, s->base_under, s->base_colour, other, t->seen_inside);
            if (sets > 1)
                base_set(t, 1, s->base_under2, s->base_colour2, other, t->seen_inside);
            for (int p = 0; p < t->n; p++)
                t->transmit[p] *= 1.0f - t->seen_inside[p];
        }
    }
    lights_to_one(t, sets);
}

static void ramp_tile(tile *t, double r0, double r1) {
    for (int p = 0; p < t->n; p++)
        t->alpha[p] = (float)clamp01((t->r[p] - r0) / (r1 - r0)) * t->inside[p];
}

/* composite.margin_alpha: opaque at the pupil's edge, clear `width` outwards */
static void margin_tile(tile *t, double width) {
    for (int p = 0; p < t->n; p++)
        t->alpha[p] = (float)clamp01((t->edge[p] + width - t->r[p]) / width) * t->inside[p];
}

/* Rows [row0, row1) of the grid into colour (size x size x 3), transmit (size x size) and
 * light (size x size x 3), and with two sets the second set's into colour2 and light2 (else they
 * may be NULL). Returns 0, or -1 for arguments out of range. */
int ic_composite_rows(const ic_scene *s, const ic_map *maps, int n_maps, const ic_layer *layers,
                      int n_layers, int row0, int row1, float *colour, float *transmit, float *light,
                      float *colour2, float *light2) {
    if (s->size <= 0 || row0 < 0 || row1 > s->size || row0 > row1 || (s->with_base && s->base_map >= n_maps)
        || !s->sample_x || !s->sample_y || !s->edge || s->margin_width <= 0.0)
        return -1;
    if (s->sets < 1 || s->sets > 2 || (s->sets == 2 && (!colour2 || !light2 || s->with_top)))
        return -1;
    const int sets = s->sets;
    const int parallax = s->shift_x != 0;
    if (parallax && (!s->shift_y || !s->shift_r || s->with_top))
        return -1;
    if (s->light_x && (!parallax || !s->light_y || !s->light_r))
        return -1;
    for (int l = 0; l < n_layers; l++)
        if (layers[l].first_map < 0 || layers[l].n_maps < 1 || layers[l].first_map + layers[l].n_maps > n_maps)
            return -1;
    const double R = s->radius, step = 2.0 * R / s->size;
    const float gain = (float)(1.0 / s->paint_threshold);
    static const double black[3] = {0.0, 0.0, 0.0};
    static __thread tile storage;             /* one per thread (60 KB: not on the stack) */
    tile *t = &storage;
    float other[TILE];

    for (int i0 = row0; i0 < row1; i0 += TILE_ROWS) {
        int i1 = i0 + TILE_ROWS < row1 ? i0 + TILE_ROWS : row1;
        for (int j0 = 0; j0 < s->size; j0 += TILE_COLS) {
            int j1 = j0 + TILE_COLS < s->size ? j0 + TILE_COLS : s->size;
            int any_inside = 0;
            t->n = 0;
            t->r_min = 1e300; t->r_max = 0.0;
            for (int i = i0; i < i1; i++)
                for (int j = j0; j < j1; j++) {
                    int p = t->n++;
                    long o = (long)i * s->size + j;
                    double x = (j + 0.5) * step - R, y = R - (i + 0.5) * step;
                    double r = sqrt(x * x + y * y);
                    double sx = s->sample_x[o], sy = s->sample_y[o];
                    double sr = sqrt(sx * sx + sy * sy);
                    t->x[p] = (float)sx; t->y[p] = (float)sy; t->r[p] = r; t->edge[p] = s->edge[o];
                    if (parallax) { t->fx[p] = s->shift_x[o]; t->fy[p] = s->shift_y[o]; t->fr[p] = s->shift_r[o]; }
                    if (s->light_x) { t->gx[p] = s->light_x[o]; t->gy[p] = s->light_y[o]; t->gr[p] = s->light_r[o]; }
                    if (sr < t->r_min) t->r_min = sr;
                    if (sr > t->r_max) t->r_max = sr;
                    /* composite.ring */
                    t->inside[p] = (float)(clamp01((r - t->edge[p]) / step + 0.5)
                                           * (s->clip_to_ring ? clamp01((R - r) / step + 0.5) : 1.0));
                    any_inside |= t->inside[p] > 0.0f;
                    for (int q = 0; q < sets; q++)
                        for (int k = 0; k < 3; k++) { t->colour[q][k][p] = 0.0f; t->light[q][k][p] = 1.0f; }
                    t->transmit[p] = 1.0f;
                }
            if (parallax) {
                t->g_max = 0.0;
                if (s->light_x)
                    for (int p = 0; p < t->n; p++) {
                        double g = sqrt((double)t->gx[p] * t->gx[p] + (double)t->gy[p] * t->gy[p]);
                        if (g > t->g_max) t->g_max = g;
                    }
                parallax_tile(t, s, maps, layers, n_layers, step, gain, other);
            } else if (any_inside) {
                if (s->with_top) {
                    ramp_tile(t, s->limbus_r0, s->limbus_r1);
                    paint_tile(t, s->limbus_colour, s->limbus_colour, 1, gain);
                    margin_tile(t, s->margin_width);
                    paint_tile(t, black, black, 1, gain);
                }
                for (int l = 0; l < n_layers; l++) {
                    const ic_layer *L = &layers[l];
                    if (t->r_max < L->r_lo || t->r_min > L->r_hi)
                        continue;                     /* alpha is exactly 0 on the whole tile */
                    const ic_map *m = &maps[L->first_map];
                    sample_tile(t, m, R, t->alpha);
                    for (int k = 1; k < L->n_maps; k++) {
                        sample_tile(t, m + k, R, other);
                        for (int p = 0; p < t->n; p++)
                            t->alpha[p] = 1.0f - (1.0f - t->alpha[p]) * (1.0f - other[p]);
                    }
                    float opacity = (float)L->opacity;
                    for (int p = 0; p < t->n; p++)
                        t->alpha[p] = t->alpha[p] * opacity * t->inside[p];
                    paint_tile(t, L->colour, L->colour2, sets, gain);
                }
                if (s->with_base) {
                    sample_tile(t, &maps[s->base_map], R, other);
                    base_set(t, 0, s->base_under, s->base_colour, other, t->inside);
                    if (sets > 1)
                        base_set(t, 1, s->base_under2, s->base_colour2, other, t->inside);
                    for (int p = 0; p < t->n; p++)
                        t->transmit[p] *= 1.0f - t->inside[p];
                }
            }
            int p = 0;
            for (int i = i0; i < i1; i++)
                for (int j = j0; j < j1; j++, p++) {
                    long o = (long)i * s->size + j;
                    for (int k = 0; k < 3; k++) {
                        colour[o * 3 + k] = t->colour[0][k][p];
                        light[o * 3 + k] = t->light[0][k][p];
                    }
                    if (sets > 1)
                        for (int k = 0; k < 3; k++) {
                            colour2[o * 3 + k] = t->colour[1][k][p];
                            light2[o * 3 + k] = t->light[1][k][p];
                        }
                    transmit[o] = t->transmit[p];
                }
        }
    }
    return 0;
}

/* ------------------------------------------------------------------------------------------------
 * A catalog index's thumbnails (catalog/gallery.py): OpenImageIO's ImageBufAlgo::resize of an
 * 8-bit image to a smaller one, its default filter there (lanczos3, width 6), operation for
 * operation, so that every thumbnail keeps its bytes. OpenImageIO evaluates the filter and iterates
 * the source pixel by pixel; this is the same arithmetic, several times cheaper (README, Performance).
 * What must agree, from OpenImageIO 3.x (imagebufalgo_xform.cpp resize_, filter.cpp lanczos3):
 * the separable path, each axis' taps computed and normalised once, per output pixel the sum over
 * the rows of taps (outer) and the columns (inner) of (wy * wx) * value, the source clamped at its
 * edges; an 8-bit value read as v * (1/255) and written as (int) clamp(v * 255 + 0.5, 0, 255). No fused multiply-adds: OpenImageIO's build rounds every
 * product (with them, thousands of a 60-item index's values differ: tests/test_catalog.py). */
#include <stdint.h>
#include <stddef.h>
#include <stdlib.h>
#ifdef __clang__
#pragma STDC FP_CONTRACT OFF
#else
#pragma GCC push_options
#pragma GCC optimize ("fp-contract=off")
#endif

static float lanczos3(float x) {
    const float a = 3.0f, ainv = 1.0f / 3.0f, m_pi = (float)M_PI;
    x = fabsf(x);
    if (x > a) return 0.0f;
    if (x < 0.0001f) return 1.0f;
    float s1 = sinf(x * ainv * m_pi);                  /* sin(x pi / 3) */
    float s3 = (-4.0f * s1 * s1 + 3.0f) * s1;          /* sin(x pi), by the triple angle */
    return a / (x * x * (m_pi * m_pi)) * s1 * s3;
}

/* One axis' taps: n_dst rows of `taps` normalised weights, and the first source index of each.
 * Returns the taps per output pixel, or -1 when more than max_taps. */
static int axis_taps(int n_src, int n_dst, int max_taps, float *w, int *first) {
    float ratio = (float)n_dst / (float)n_src, pixel = 1.0f / (float)n_dst;
    int rad = (int)ceilf(3.0f / ratio), n = 2 * rad + 1;
    if (n > max_taps) return -1;
    for (int x = 0; x < n_dst; x++) {
        float at = 0.0f + (((float)x + 0.5f) * pixel) * (float)n_src;
        int i0 = (int)floorf(at);
        float frac = at - (float)i0, total = 0.0f;
        for (int i = 0; i < n; i++) {
            float v = lanczos3(ratio * ((float)(i - rad) - (frac - 0.5f)));
            w[x * n + i] = v;
            total += v;
        }
        if (total != 0.0f)
            for (int i = 0; i < n; i++) w[x * n + i] /= total;
        first[x] = i0 - rad;
    }
    return n;
}

static inline uint8_t to_u8(float v) {
    v = v * 255.0f + 0.5f;
    return (uint8_t)(v < 0.0f ? 0.0f : (v > 255.0f ? 255.0f : v));
}

/* One output row, all its pixels at once, from the source read as floats, v * (1/255) each (made
 * once per source value rather than once per tap: 11 x 11 taps at 256 -> 160 px read each value
 * ~30 times), with the taps' loop outside the pixels' one (xw_t, cols_t: the tables transposed,
 * tap-major), so that the compiler runs the pixels of a row side by side. Each pixel's sum runs
 * over the rows of taps (outer) and the columns (inner) in order. OpenImageIO skips a zero weight;
 * adding its +-0 products changes no sum (a sum is never -0), so nothing is skipped here. nc is a
 * constant in each call below, so its loop unrolls. */
static inline void resize_row_f(const float *src, int sw, int sh, int nc, int y, int dw, int tx, int ty,
                                const float *xw_t, const int *cols_t, const float *wy, const int *fy,
                                float *restrict pel) {
    const float *yw = wy + (size_t)y * ty;
    for (int k = 0; k < dw * nc; k++) pel[k] = 0.0f;
    for (int j = 0; j < ty; j++) {
        float wj = yw[j];
        int sy = fy[y] + j;
        sy = sy < 0 ? 0 : (sy >= sh ? sh - 1 : sy);
        const float *restrict line = src + (size_t)sy * sw * nc;
        for (int i = 0; i < tx; i++) {
            const float *restrict xw = xw_t + (size_t)i * dw;
            const int *restrict cx = cols_t + (size_t)i * dw;
            for (int x = 0; x < dw; x++) {
                float w = wj * xw[x];
                const float *q = line + cx[x];
                for (int c = 0; c < nc; c++) pel[(size_t)x * nc + c] += w * q[c];
            }
        }
    }
}

/* src: sh x sw x nc bytes (nc 1..4); dst: dh x dw x nc, no larger than src on either axis.
 * The caller's scratch: wx (max_taps x dw), fx (dw), wy (max_taps x dh), fy (dh), pel (dw x nc),
 * fsrc (sw x sh x nc floats), xw_t, cols_t (max_taps x dw). */
int ic_resize_u8(const uint8_t *src, int sw, int sh, int nc, uint8_t *dst, int dw, int dh,
                 float *wx, int *fx, float *wy, int *fy, float *pel, int max_taps,
                 float *fsrc, float *xw_t, int *cols_t) {
    if (nc < 1 || nc > 4 || dw < 1 || dh < 1 || dw > sw || dh > sh)
        return -1;
    int tx = axis_taps(sw, dw, max_taps, wx, fx), ty = axis_taps(sh, dh, max_taps, wy, fy);
    if (tx < 0 || ty < 0)
        return -1;
    size_t n = (size_t)sw * sh * nc;
    for (size_t k = 0; k < n; k++) fsrc[k] = (float)src[k] * (1.0f / 255.0f);   /* each value once */
    for (int x = 0; x < dw; x++)            /* each tap's source column, clamped at the edges; tap-major */
        for (int i = 0; i < tx; i++) {
            int sx = fx[x] + i;
            cols_t[(size_t)i * dw + x] = (sx < 0 ? 0 : (sx >= sw ? sw - 1 : sx)) * nc;
            xw_t[(size_t)i * dw + x] = wx[(size_t)x * tx + i];
        }
    for (int y = 0; y < dh; y++) {
        if (nc == 3) resize_row_f(fsrc, sw, sh, 3, y, dw, tx, ty, xw_t, cols_t, wy, fy, pel);
        else if (nc == 1) resize_row_f(fsrc, sw, sh, 1, y, dw, tx, ty, xw_t, cols_t, wy, fy, pel);
        else resize_row_f(fsrc, sw, sh, nc, y, dw, tx, ty, xw_t, cols_t, wy, fy, pel);
        for (int k = 0; k < dw * nc; k++) dst[(size_t)y * dw * nc + k] = to_u8(pel[k]);
    }
    return 0;
}

/* ------------------------------------------------------------------------------------------------
 * Four inner loops of the seeded textures' generators (textures/generators.py), the same float
 * operations as its numpy, in the same order (the contraction pragma above holds here too), so a
 * map is the same bits either way (tests/test_textures.py); a data-set item makes ~50 maps. */

/* polar_to_square's bilinear gather: out[k] of n pixels from the polar canvas, flat, read at the
 * table's indices i00[k], i10[k] (and the next column, + 1) with weights wt[k] (around), wr[k]
 * (along the radius): near = a + (b - a) wt, far likewise, near + (far - near) wr, in float. */
void ic_polar_gather(const float *flat, const int64_t *i00, const int64_t *i10, const float *wt,
                     const float *wr, long n, float *out) {
    for (long k = 0; k < n; k++) {
        float a = flat[i00[k]], b = flat[i10[k]];
        float near = a + (b - a) * wt[k];
        a = flat[i00[k] + 1]; b = flat[i10[k] + 1];
        float far = a + (b - a) * wt[k];
        out[k] = near + (far - near) * wr[k];
    }
}

/* _box_blur_axis: each line along `axis` (0: down the columns, 1: along the rows) padded with its
 * edge values, r + 1 before and r after, summed in double from its start (numpy's cumsum, one
 * element after another), and out[i] = (float)((S[i + 2r + 1] - S[i]) / (2r + 1)).
 * sums: the caller's scratch of (the line's length + 2r + 1) doubles, times w for axis 0, whose
 * columns are summed side by side, a row at a time (contiguous, as numpy's cumsum along axis 0). */
int ic_box_blur_axis(const float *in, int h, int w, int r, int axis, float *out, double *sums) {
    if (h < 1 || w < 1 || r < 1 || (axis != 0 && axis != 1))
        return -1;
    const int width = 2 * r + 1;
    if (axis == 0) {
        const int rows = h + width;
        for (int k = 0; k < rows; k++) {
            int i = k < r + 1 ? 0 : (k - (r + 1) < h ? k - (r + 1) : h - 1);    /* the padded row's source */
            const float *src = in + (long)i * w;
            double *row = sums + (long)k * w;
            if (k == 0)
                for (int j = 0; j < w; j++) row[j] = (double)src[j];
            else
                for (int j = 0; j < w; j++) row[j] = row[j - w] + (double)src[j];
        }
        for (int i = 0; i < h; i++) {
            const double *hi = sums + (long)(i + width) * w, *lo = sums + (long)i * w;
            for (int j = 0; j < w; j++) out[(long)i * w + j] = (float)((hi[j] - lo[j]) / (double)width);
        }
        return 0;
    }
    for (int l = 0; l < h; l++) {
        const float *src = in + (long)l * w;
        float *dst = out + (long)l * w;
        double acc = 0.0;
        int k = 0;
        for (int i = 0; i < r + 1; i++) sums[k++] = acc += (double)src[0];
        for (int i = 0; i < w; i++) sums[k++] = acc += (double)src[i];
        for (int i = 0; i < r; i++) sums[k++] = acc += (double)src[w - 1];
        for (int i = 0; i < w; i++) dst[i] = (float)((sums[i + width] - sums[i]) / (double)width);
    }
    return 0;
}

/* warp_around's gather: the canvas (n_theta x n_rho, flat) read at row f (float, per pixel: the
 * row plus its shift), between rows floor(f) and the next (both round the circle), in numpy's
 * types: t = f - floor(f) and the blend in double, (double)a + (double)(b - a) * t. */
void ic_warp_gather(const float *flat, int n_theta, int n_rho, const float *f, double *out) {
    for (int i = 0; i < n_theta; i++)
        for (int j = 0; j < n_rho; j++) {
            long k = (long)i * n_rho + j;
            int i0 = (int)floorf(f[k]);
            double t = (double)f[k] - (double)i0;
            /* round the circle: a warp moves a row by a few rows, so a step either way does it
             * without the division (the modulo was a quarter of this loop's time) */
            if (i0 >= n_theta && i0 < 2 * n_theta) i0 -= n_theta;
            else if (i0 < 0 && i0 >= -n_theta) i0 += n_theta;
            else if (i0 < 0 || i0 >= n_theta) {
                i0 %= n_theta;
                if (i0 < 0) i0 += n_theta;
            }
            int i1 = i0 + 1 == n_theta ? 0 : i0 + 1;
            float a = flat[(long)i0 * n_rho + j], b = flat[(long)i1 * n_rho + j];
            out[k] = (double)a + (double)(b - a) * t;
        }
}

/* splat_dots' max-compositing (numpy's maximum.at): image[at[k]] = max(image[at[k]], value[k]),
 * the image's value kept on a tie, as np.maximum keeps its first argument. */
void ic_scatter_max(float *image, const int64_t *at, const float *value, long n) {
    for (long k = 0; k < n; k++)
        if (value[k] > image[at[k]]) image[at[k]] = value[k];
}

#ifndef __clang__
#pragma GCC pop_options
#endif
