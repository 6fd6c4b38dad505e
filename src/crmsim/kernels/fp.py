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


@intrinsic
def f64_to_bits(typingctx, x):
    """The IEEE-754 bits of a float64, as uint64 (a bit cast: vectorises, unlike a memory view)."""
    sig = types.uint64(types.float64)

    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], ir.IntType(64))
    return sig, codegen


@intrinsic
def bits_to_f64(typingctx, x):
    """The float64 with the given IEEE-754 bits (uint64)."""
    sig = types.float64(types.uint64)

    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], ir.DoubleType())
    return sig, codegen


@intrinsic
def fma(typingctx, a, b, c):
    """a * b + c rounded once (llvm.fma: a hardware FMA where there is one, else an exact library call)."""
    sig = types.float64(types.float64, types.float64, types.float64)

    def codegen(context, builder, signature, args):
        return builder.fma(args[0], args[1], args[2])
    return sig, codegen


# single precision, for the noise generator's arithmetic on eight lanes of a 256-bit vector
@intrinsic
def f32_to_bits(typingctx, x):
    """The IEEE-754 bits of a float32, as uint32 (a bit cast)."""
    sig = types.uint32(types.float32)

    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], ir.IntType(32))
    return sig, codegen


@intrinsic
def bits_to_f32(typingctx, x):
    """The float32 with the given IEEE-754 bits (uint32)."""
    sig = types.float32(types.uint32)

    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], ir.FloatType())
    return sig, codegen


@intrinsic
def fma32(typingctx, a, b, c):
    """a * b + c in float32, rounded once (llvm.fma.f32)."""
    sig = types.float32(types.float32, types.float32, types.float32)

    def codegen(context, builder, signature, args):
        return builder.fma(args[0], args[1], args[2])
    return sig, codegen
