#pragma once
// Private: optimised kernels for the serial N_Vector's hot operations (src/fast_nvector.cpp).
// Kept apart from sundials_wrappers.hpp so that tests can include it without KLU's headers.

#include <nvector/nvector_serial.h>

namespace formpursuit::sundials {

/// Re-points the hot operations of `v`'s (serial) ops table at formpursuit's optimised,
/// bit-for-bit equivalent kernels: linearsum, const, prod, div, scale, abs, inv, addconst,
/// dotprod (GMRES), maxnorm, wrmsnorm, and the fused linearcombination, scaleaddmulti and scale / linearsum /
/// const vector-array operations (with the arithmetic of CVODE's non-fused fallbacks, which
/// is what runs without them). Call it before CVodeInit: N_VClone copies the table.
void install_fast_vector_ops(N_Vector v);

}  // namespace formpursuit::sundials
