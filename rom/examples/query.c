/* Example of the hoogoven-rom C ABI: load a model file, list its parameters
 * with their training box, query the middle of the box and a point outside
 * it, print every value with its held-out error.
 *
 * Build (see rom/tests/capi.rs, which does this and runs it):
 *   cargo rustc -p hoogoven-rom --features capi --lib --crate-type staticlib
 *   cc rom/examples/query.c -I rom/include target/debug/libhoogoven_rom.a -lpthread -ldl -lm
 * Run: ./a.out MODEL
 * Exit status 0 when every check below holds. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include "hoogoven_rom.h"

int main(int argc, char **argv) {
    char err[512];
    if (argc < 2) {
        fprintf(stderr, "usage: %s MODEL\n", argv[0]);
        return 2;
    }
    HgModel *model = hg_model_load_file(argv[1], err, sizeof err);
    if (!model) {
        fprintf(stderr, "cannot load: %s\n", err);
        return 3;
    }
    size_t np = hg_model_n_params(model), nv = hg_model_n_values(model);
    double *params = calloc(np, sizeof(double));
    double *oob = calloc(np, sizeof(double));
    double *values = calloc(nv, sizeof(double));
    double *errors = calloc(nv, sizeof(double));
    printf("parameters %zu, values %zu\n", np, nv);
    for (size_t i = 0; i < np; i++) {
        char name[64];
        double lo, hi;
        if (hg_model_param_name(model, i, name, sizeof name) != HG_OK ||
            hg_model_param_box(model, i, &lo, &hi) != HG_OK) {
            fprintf(stderr, "parameter %zu: no name or box\n", i);
            return 4;
        }
        params[i] = 0.5 * (lo + hi);
        printf("param %s [%g, %g] -> %g\n", name, lo, hi, params[i]);
    }
    int rc = hg_model_query(model, params, np, values, errors, nv, oob);
    if (rc != HG_OK) {
        fprintf(stderr, "query in the middle of the box: code %d\n", rc);
        return 5;
    }
    for (size_t v = 0; v < nv; v++) {
        char name[96];
        hg_model_value_name(model, v, name, sizeof name);
        printf("value %s = %.9g +- %.3g\n", name, values[v], errors[v]);
    }
    /* Half a box width above the first parameter's maximum. */
    double lo, hi;
    hg_model_param_box(model, 0, &lo, &hi);
    params[0] = hi + 0.5 * (hi - lo);
    rc = hg_model_query(model, params, np, values, errors, nv, oob);
    printf("outside: code %d, out_of_box[0] = %.6f\n", rc, oob[0]);
    if (rc != HG_OUT_OF_BOX || fabs(oob[0] - 0.5) > 1e-12) {
        fprintf(stderr, "expected HG_OUT_OF_BOX with out_of_box[0] = 0.5\n");
        return 6;
    }
    /* Errors are codes, not crashes. */
    if (hg_model_query(model, params, np + 1, values, errors, nv, NULL) != HG_ERR_PARAM_COUNT) return 7;
    params[0] = NAN;
    if (hg_model_query(model, params, np, values, errors, nv, NULL) != HG_ERR_NOT_FINITE) return 8;
    if (hg_model_query(model, params, np, values, errors, nv - 1, NULL) != HG_ERR_BUFFER) return 9;
    if (hg_model_load_bytes((const unsigned char *)"garbage", 7, err, sizeof err) != NULL) return 10;
    printf("garbage bytes refused: %s\n", err);
    hg_model_free(model);
    free(params);
    free(oob);
    free(values);
    free(errors);
    printf("ok\n");
    return 0;
}
