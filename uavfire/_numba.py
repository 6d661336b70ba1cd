"""Numba flags for every kernel in uavfire, in one place.

Kernels import :func:`njit` from here and never pass flags themselves, so that
caching, fastmath and bounds checking are decided once for the whole package.

``cache=True`` writes compiled kernels next to their source modules (inside the
checkout for an editable install), or into ``NUMBA_CACHE_DIR`` when set. CI
compiles everything cold, so large kernels should stay few.
"""

from __future__ import annotations

import numba
from llvmlite import ir
from numba.core import cgutils, types
from numba.extending import intrinsic

#: Flags shared by every kernel. ``fastmath`` stays off: A* costs are compared
#: to MovingAI optimal lengths at 1e-3 and must not depend on reassociation.
JIT_FLAGS: dict = {"cache": True, "nogil": True, "fastmath": False, "boundscheck": False}


def njit(*args, **kwargs):
    """``numba.njit`` with the package flags (extra keyword arguments override)."""
    flags = {**JIT_FLAGS, **kwargs}
    if args and callable(args[0]) and len(args) == 1:
        return numba.njit(**flags)(args[0])
    return numba.njit(*args, **flags)


# Low-level helpers the search loops share (JPS, SIPP, the heap): code generation, not flags, but
# numba's internals stay in this one module too.


@intrinsic
def borrowed(typingctx, arr):
    """``arr`` without its memory owner: the same data, shape and strides, a null meminfo.

    Numba increments and decrements an array argument's reference count (an atomic add,
    ``lock``-prefixed, about 20 cycles each) on entry to and exit from every function that
    is not inlined, and on inlined helper calls: in the search loops, whose helpers take
    several arrays several times an expansion, that was 10 % of JPS's time on the 50 M-voxel
    map and 18-20 % of SIPP's on its bench legs (``perf``: ``NRT_incref``/``NRT_decref``).
    On a null meminfo both are a null test. A borrowed view is valid only while its owner is
    alive: a kernel borrows its own arguments, which its caller holds for the whole call, and
    never returns a borrowed view.
    """
    if not isinstance(arr, types.Array):
        return None

    def codegen(context, builder, sig, args):
        ary = context.make_array(sig.args[0])(context, builder, args[0])
        out = context.make_array(sig.return_type)(context, builder)
        for name in ("data", "shape", "strides", "itemsize", "nitems"):
            setattr(out, name, getattr(ary, name))
        out.meminfo = cgutils.get_null_value(out.meminfo.type)
        out.parent = cgutils.get_null_value(out.parent.type)
        return out._getvalue()

    return arr(arr), codegen


@intrinsic
def prefetch(typingctx, arr, i):
    """Ask the cache for the line of ``arr[i]`` (``llvm.prefetch``: read, keep in all levels,
    data): a hint, no value, no wait, no fault past the end; no effect on results."""
    if not isinstance(arr, types.Array) or not isinstance(i, types.Integer):
        return None

    def codegen(context, builder, sig, args):
        ary = context.make_array(sig.args[0])(context, builder, args[0])
        ptr = cgutils.get_item_pointer(context, builder, sig.args[0], ary, [args[1]], wraparound=False)
        i8p = ir.IntType(8).as_pointer()
        i32 = ir.IntType(32)
        fn = cgutils.get_or_insert_function(builder.module, ir.FunctionType(ir.VoidType(), [i8p, i32, i32, i32]),
                                            "llvm.prefetch.p0i8")
        builder.call(fn, [builder.bitcast(ptr, i8p), i32(0), i32(3), i32(1)])
        return context.get_dummy_value()

    return types.none(arr, i), codegen


def _bit_count_intrinsic(name):
    """An intrinsic for ``llvm.NAME`` (``cttz``/``ctlz``) on an integer, its width's own variant."""

    @intrinsic
    def _count(typingctx, x):
        if not isinstance(x, types.Integer):
            return None

        def codegen(context, builder, sig, args):
            ty = context.get_value_type(sig.args[0])
            fn = cgutils.get_or_insert_function(builder.module, ir.FunctionType(ty, [ty, ir.IntType(1)]),
                                                f"llvm.{name}.i{ty.width}")
            return builder.zext(builder.call(fn, [args[0], ir.IntType(1)(0)]), ir.IntType(64))

        return types.int64(x), codegen

    return _count


#: trailing / leading zero count of a nonzero integer, as int64: one instruction (tzcnt / lzcnt), not a loop
cttz = _bit_count_intrinsic("cttz")
ctlz = _bit_count_intrinsic("ctlz")


@intrinsic
def min8(typingctx, arr, i):
    """``(m, mask)``: the least of the 8 float64 ``arr[i] .. arr[i + 7]`` (no NaN among them) and
    the lanes equal to it (bit ``k`` set: ``arr[i + k] == m``), as one vector load, three
    rotate-and-min steps and one vector compare (AVX-512 or two AVX halves) instead of
    a branch per element; the caller makes sure all 8 are in the array."""
    if not (isinstance(arr, types.Array) and arr.dtype == types.float64 and isinstance(i, types.Integer)):
        return None

    def codegen(context, builder, sig, args):
        ary = context.make_array(sig.args[0])(context, builder, args[0])
        ptr = cgutils.get_item_pointer(context, builder, sig.args[0], ary, [args[1]], wraparound=False)
        vt = ir.VectorType(ir.DoubleType(), 8)
        v = builder.load(builder.bitcast(ptr, vt.as_pointer()), align=8)
        m = v
        for step in (4, 2, 1):  # after the rotations by 4, 2, 1 every lane holds the least of all 8
            rot = ir.Constant(ir.VectorType(ir.IntType(32), 8), [(k + step) % 8 for k in range(8)])
            r = builder.shuffle_vector(m, m, rot)
            m = builder.select(builder.fcmp_ordered("<", r, m), r, m)
        eq = builder.fcmp_ordered("==", v, m)
        mask = builder.zext(builder.bitcast(eq, ir.IntType(8)), ir.IntType(64))
        least = builder.extract_element(m, ir.IntType(32)(0))
        return context.make_tuple(builder, sig.return_type, [least, mask])

    return types.Tuple((types.float64, types.int64))(arr, i), codegen


@intrinsic
def max_dot3_8(typingctx, wx, wy, wz, i, x, y, z):
    """The greatest of ``wx[k] * x + wy[k] * y + wz[k] * z`` over ``k = i .. i + 7`` (float64 arrays,
    float64 scalars), evaluated lane by lane in that order (two products, a sum, a product, a sum:
    each lane rounds as the scalar expression does, no fused multiply-add) with 8-lane vector
    instructions; the caller makes sure all 8 are in the arrays."""
    arrs = (wx, wy, wz)
    if not all(isinstance(a, types.Array) and a.dtype == types.float64 for a in arrs):
        return None
    if not isinstance(i, types.Integer) or not all(isinstance(s, types.Float) for s in (x, y, z)):
        return None

    def codegen(context, builder, sig, args):
        vt = ir.VectorType(ir.DoubleType(), 8)
        lanes = []
        for k in range(3):
            ary = context.make_array(sig.args[k])(context, builder, args[k])
            ptr = cgutils.get_item_pointer(context, builder, sig.args[k], ary, [args[3]], wraparound=False)
            lanes.append(builder.load(builder.bitcast(ptr, vt.as_pointer()), align=8))
        zero8 = ir.Constant(ir.VectorType(ir.IntType(32), 8), [0] * 8)
        splat = []
        for s in args[4:7]:
            one = builder.insert_element(ir.Constant(vt, ir.Undefined), s, ir.IntType(32)(0))
            splat.append(builder.shuffle_vector(one, one, zero8))
        v = builder.fadd(builder.fmul(lanes[0], splat[0]), builder.fmul(lanes[1], splat[1]))
        v = builder.fadd(v, builder.fmul(lanes[2], splat[2]))
        for step in (4, 2, 1):
            rot = ir.Constant(ir.VectorType(ir.IntType(32), 8), [(k + step) % 8 for k in range(8)])
            r = builder.shuffle_vector(v, v, rot)
            v = builder.select(builder.fcmp_ordered(">", r, v), r, v)
        return builder.extract_element(v, ir.IntType(32)(0))

    return types.float64(wx, wy, wz, i, x, y, z), codegen


def _load_cached_without_registries() -> None:
    """Load a cached kernel without importing numba's compile-time implementation registries.

    numba's ``Cache.load_overload`` calls ``target_context.refresh()`` before it reads a cached
    kernel. The first such call imports every lowering registry numba has (``arraymath``, the
    unicode, list, set, dict and random implementations, ``linalg`` and, for its BLAS check,
    ``scipy.linalg``): 0.3-0.4 s of a warm run's 2.5-3.5 s to its first plan (docs/benchmarks.md,
    "The cold start, tenth sitting"), though loading machine code from the cache uses none of
    them. What a cached kernel does need at load is in the LLVM symbol table: the NRT's
    functions (``rtsys.initialize``, which ``refresh`` calls first), the C helpers and math
    functions (installed when the target context is made) and the hash secret that
    ``numba.cpython.hashing`` adds on import (for kernels that hash strings). This load does
    those and nothing else. A cache miss compiles as before: numba's compiler calls
    ``refresh()`` itself before it types anything, so the registries load then.
    """
    from numba.core import caching
    from numba.core.runtime import rtsys

    def load_overload(self, sig, target_context):
        rtsys.initialize(target_context)
        import numba.cpython.hashing  # noqa: F401  (its import adds the hash-secret symbols)

        with self._guard_against_spurious_io_errors():
            return self._load_overload(sig, target_context)

    load_overload.__doc__ = caching.Cache.load_overload.__doc__
    caching.Cache.load_overload = load_overload


_load_cached_without_registries()
