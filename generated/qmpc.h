/* generated — do not edit. Written by `make codegen` (python -m codegen) from
 * codegen/model.py and codegen/templates/; edit those and regenerate. */
/* quadmpc public API: include this one header. */
#ifndef QMPC_H
#define QMPC_H

#include "qmpc_status.h"
#include "qmpc_f64_axis.h"
#include "qmpc_f64_guidance.h"
#include "qmpc_f64_flight.h"
#include "qmpc_f32_axis.h"
#include "qmpc_f32_guidance.h"
#include "qmpc_f32_flight.h"
#include "qmpc_s64_axis.h"
#include "qmpc_s64_guidance.h"
#include "qmpc_s64_flight.h"
#include "qmpc_s32_axis.h"
#include "qmpc_s32_guidance.h"
#include "qmpc_s32_flight.h"

#endif
