// Compiled by tests/core/CMakeLists.txt as if it were part of core/linalg, which sits below
// core/spline: the first include is linalg's own and is found; the second must not be.
#include "core/linalg/difference_penalty.h"
#include "core/spline/bspline_basis.h"
