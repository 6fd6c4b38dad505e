"""Floating-point primitives for numba kernels that numba does not expose: bit casts and fused multiply-add.

Plain LLVM instructions (``bitcast``, ``llvm.fma``), so they inline and
vectorise like arithmetic.  ``fma`` fixes the rounding of a multiply-add
whatever the compiler's contraction flags: code that must give the same bits
in a scalar kernel and in the contracting lane kernel (the noise generator,
the sensor model) is written with it.
"""
from llvmlite import ir
from numba.core import types
from numba.extending import intrinsic


def _bit_cast(name, from_type, to_type, to_ir, doc):
    """An intrinsic reinterpreting the bits of a from_type value as to_type (an LLVM ``bitcast``)."""
    def cast(typingctx, x):
        def codegen(context, builder, signature, args):
            return builder.bitcast(args[0], to_ir)
        return to_type(from_type), codegen
    cast.__name__ = cast.__qualname__ = name
    cast.__doc__ = doc
    return intrinsic(cast)


def _fused_multiply_add(name, fp_type, doc):
    """An intrinsic a * b + c on fp_type values, rounded once (``llvm.fma``)."""
    def fused(typingctx, a, b, c):
        def codegen(context, builder, signature, args):
            return builder.fma(args[0], args[1], args[2])
        return fp_type(fp_type, fp_type, fp_type), codegen
    fused.__name__ = fused.__qualname__ = name
    fused.__doc__ = doc
    return intrinsic(fused)


f64_to_bits = _bit_cast("f64_to_bits", types.float64, types.uint64, ir.IntType(64),
                        "The IEEE-754 bits of a float64, as uint64 (a bit cast: vectorises, unlike a memory view).")
bits_to_f64 = _bit_cast("bits_to_f64", types.uint64, types.float64, ir.DoubleType(),
                        "The float64 with the given IEEE-754 bits (uint64).")
fma = _fused_multiply_add("fma", types.float64, "a * b + c rounded once (llvm.fma: a hardware FMA where there is "
                          "one, else an exact library call).")
# single precision, for the noise generator's arithmetic on eight lanes of a 256-bit vector
f32_to_bits = _bit_cast("f32_to_bits", types.float32, types.uint32, ir.IntType(32),
                        "The IEEE-754 bits of a float32, as uint32 (a bit cast).")
bits_to_f32 = _bit_cast("bits_to_f32", types.uint32, types.float32, ir.FloatType(),
                        "The float32 with the given IEEE-754 bits (uint32).")
fma32 = _fused_multiply_add("fma32", types.float32, "a * b + c in float32, rounded once (llvm.fma.f32).")
