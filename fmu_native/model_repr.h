/* Python's repr of a double (the shortest string that reads back to it), so that native models and the layer
 * quote values in messages as the Python FMUs do. Header-only (static inline), so that a model's core can use it
 * without the FMI layer and an FMU's list of sources stays the model's own. */
#ifndef MODEL_REPR_H
#define MODEL_REPR_H

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* buffer: at least 32 characters */
static inline void model_repr(double value, char *buffer) {
    char digits[40];
    int precision, exponent, decimals;
    if (isnan(value)) { strcpy(buffer, "nan"); return; }
    if (isinf(value)) { strcpy(buffer, value > 0 ? "inf" : "-inf"); return; }
    for (precision = 1; precision < 17; precision++) {  /* the fewest digits that read back to the same double */
        snprintf(digits, sizeof digits, "%.*e", precision - 1, value);
        if (strtod(digits, NULL) == value) break;
    }
    snprintf(digits, sizeof digits, "%.*e", precision - 1, value);
    exponent = atoi(strchr(digits, 'e') + 1);
    if (exponent < -4 || exponent >= 16) {  /* where Python's repr switches to the exponent form */
        strcpy(buffer, digits);
        return;
    }
    decimals = precision - 1 - exponent;
    snprintf(buffer, 32, "%.*f", decimals > 0 ? decimals : 0, value);
    if (!strchr(buffer, '.')) strcat(buffer, ".0");
}

#endif
