//! The one GEMM of the crate, [`matmul`]: every product the networks compute goes
//! through it, in an order fixed so that results are the same bit for bit on every
//! x86-64 CPU (and off x86-64).
//!
//! Each element of `c` is one chain of fused multiply-adds over `p = 0..k` in order,
//! from 0 (or from `c`'s own value when accumulating):
//! `c_ij = fma(a_i,k-1, b_k-1,j, … fma(a_i1, b_1j, fma(a_i0, b_0j, c⁰_ij)))`.
//! Vector width decides only how many elements advance side by side, never the order
//! inside one, so the AVX-512, AVX2 and portable copies of the kernel agree exactly
//! ([`Isa`] picks one at run time), and so do the fused [`dense`](crate::dense) kernel
//! and its fallback. A general-purpose GEMM (the `gemm` crate, used here before) splits
//! `k` into blocks sized from the CPU's caches and the call's shape and adds the blocks'
//! sums: the same seed then learned a different reward on each machine.
#![allow(unsafe_code)]

use std::cell::RefCell;
use std::sync::OnceLock;

use crate::NnError;

/// Whether an operand is used as stored or transposed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Trans {
    /// As stored (row-major).
    No,
    /// Transposed.
    Yes,
}

/// A compiled copy of the kernels: they compute the same numbers, at different speeds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Isa {
    /// Plain code for baseline x86-64 (or any target); `f32::mul_add` per element.
    Portable,
    /// AVX2 with FMA: 8 lanes.
    Avx2,
    /// AVX-512F: 16 lanes, and the fused [`dense`](crate::dense) kernel.
    Avx512,
}

/// The environment variable that pins [`Isa::active`] (`portable`, `avx2`, `avx512`).
pub const ISA_ENV: &str = "DARL_NN_ISA";

impl Isa {
    /// Every copy, slowest first.
    pub const ALL: [Isa; 3] = [Isa::Portable, Isa::Avx2, Isa::Avx512];

    /// Its name, as [`ISA_ENV`] takes it.
    pub fn name(self) -> &'static str {
        match self {
            Isa::Portable => "portable",
            Isa::Avx2 => "avx2",
            Isa::Avx512 => "avx512",
        }
    }

    /// Whether this CPU runs it.
    pub fn supported(self) -> bool {
        #[cfg(target_arch = "x86_64")]
        {
            match self {
                Isa::Portable => true,
                Isa::Avx2 => {
                    std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma")
                }
                Isa::Avx512 => {
                    std::is_x86_feature_detected!("avx512f") && std::is_x86_feature_detected!("fma")
                }
            }
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            self == Isa::Portable
        }
    }

    /// The fastest copy this CPU runs.
    pub fn detected() -> Isa {
        Isa::ALL
            .into_iter()
            .rev()
            .find(|i| i.supported())
            .unwrap_or(Isa::Portable)
    }

    /// The copy [`ISA_ENV`] asks for: `Ok(None)` when it is unset, an error when it
    /// names no copy or one this CPU cannot run.
    pub fn from_env() -> Result<Option<Isa>, NnError> {
        match std::env::var(ISA_ENV) {
            Ok(value) => Isa::pin(&value).map(Some),
            Err(std::env::VarError::NotPresent) => Ok(None),
            Err(e) => Err(NnError::Config(format!("{ISA_ENV}: {e}"))),
        }
    }

    /// The copy `value` names, if this CPU runs it.
    pub fn pin(value: &str) -> Result<Isa, NnError> {
        let isa = Isa::ALL
            .into_iter()
            .find(|i| i.name() == value.trim())
            .ok_or_else(|| {
                NnError::Config(format!(
                    "{ISA_ENV}={value:?}: expected one of portable, avx2, avx512"
                ))
            })?;
        if !isa.supported() {
            return Err(NnError::Config(format!(
                "{ISA_ENV}={value}: this CPU does not have {}",
                isa.name()
            )));
        }
        Ok(isa)
    }

    /// The copy this process runs, fixed at its first use: [`ISA_ENV`]'s, else
    /// [`Isa::detected`]. Binaries refuse a bad [`ISA_ENV`] at start
    /// ([`Isa::from_env`]); here one is reported on stderr and ignored. The numbers do
    /// not depend on the copy; the speed does.
    pub fn active() -> Isa {
        static ACTIVE: OnceLock<Isa> = OnceLock::new();
        *ACTIVE.get_or_init(|| match Isa::from_env() {
            Ok(pinned) => pinned.unwrap_or_else(Isa::detected),
            Err(e) => {
                let isa = Isa::detected();
                // Not eprintln!: it panics when stderr cannot be written.
                use std::io::Write;
                let _ = writeln!(std::io::stderr(), "darl-nn: {e}; running {}", isa.name());
                isa
            }
        })
    }
}

/// `c = accumulate·c + op(a) · op(b)` on row-major buffers, single-threaded, each
/// element summed in the fixed order of the module's doc.
///
/// Shapes: `op(a)` is `[m, k]`, `op(b)` is `[k, n]`, `c` is `[m, n]`; `a` is stored
/// `[m, k]` (or `[k, m]` when transposed), `b` likewise.
///
/// # Panics
/// If a buffer is shorter than its shape: a programming error inside this crate,
/// never a consequence of user input (callers size buffers from the network shape).
#[allow(clippy::too_many_arguments)]
pub fn matmul(
    c: &mut [f32],
    a: &[f32],
    ta: Trans,
    b: &[f32],
    tb: Trans,
    m: usize,
    k: usize,
    n: usize,
    accumulate: bool,
) {
    matmul_on(Isa::active(), c, a, ta, b, tb, m, k, n, accumulate);
}

/// Whether a buffer of `len` holds a `[rows, cols]` matrix: the product checked, as a
/// shape whose size wraps would pass a plain comparison.
pub(crate) fn fits(len: usize, rows: usize, cols: usize) -> bool {
    rows.checked_mul(cols).is_some_and(|size| len >= size)
}

/// [`matmul`] on a given copy of the kernel (which must be [`Isa::supported`]).
#[allow(clippy::too_many_arguments)]
pub(crate) fn matmul_on(
    isa: Isa,
    c: &mut [f32],
    a: &[f32],
    ta: Trans,
    b: &[f32],
    tb: Trans,
    m: usize,
    k: usize,
    n: usize,
    accumulate: bool,
) {
    assert!(
        fits(c.len(), m, n) && fits(a.len(), m, k) && fits(b.len(), k, n),
        "matmul: buffer too small"
    );
    assert!(
        isa.supported(),
        "matmul: {} is not supported here",
        isa.name()
    );
    if m == 0 || n == 0 {
        return;
    }
    if k == 0 {
        if !accumulate {
            c[..m * n].fill(0.0);
        }
        return;
    }
    // Element (r, col) of a row-major [rows, cols] buffer is at r·cols + col; a
    // transpose swaps the strides.
    let a = match ta {
        Trans::No => View::new(a, k, 1),
        Trans::Yes => View::new(a, 1, m),
    };
    let b = match tb {
        Trans::No => View::new(b, n, 1),
        Trans::Yes => View::new(b, 1, k),
    };
    // A narrow output of a product whose `a` is transposed (the weight gradient of a
    // layer with few outputs: `[in, batch] · [batch, out]`) runs as cᵀ = op(b)ᵀ op(a)ᵀ,
    // wide in `in` and with op(a)ᵀ's rows contiguous; each element's chain is the
    // same either way.
    let p = if ta == Trans::Yes && n < 8 && m > n {
        Problem {
            a: b.t(),
            b: a.t(),
            c_rs: 1,
            c_cs: n,
            m: n,
            k,
            n: m,
            accumulate,
        }
    } else {
        Problem {
            a,
            b,
            c_rs: n,
            c_cs: 1,
            m,
            k,
            n,
            accumulate,
        }
    };
    PACKS.with_borrow_mut(|packs| match isa {
        // SAFETY: `supported` above checked the CPU features of these copies.
        #[cfg(target_arch = "x86_64")]
        Isa::Avx512 => unsafe {
            shaped(
                &p,
                c,
                packs,
                kernels::avx512_wide,
                kernels::avx512_row,
                kernels::avx512_column,
            )
        },
        #[cfg(target_arch = "x86_64")]
        Isa::Avx2 => unsafe {
            shaped(
                &p,
                c,
                packs,
                kernels::avx2_wide,
                kernels::avx2_row,
                kernels::avx2_column,
            )
        },
        // SAFETY: the portable copies need no CPU feature.
        _ => unsafe {
            shaped(
                &p,
                c,
                packs,
                kernels::portable_wide,
                kernels::portable_row,
                kernels::portable_column,
            )
        },
    });
}

/// A strided matrix view: element `(r, col)` at `r · rs + col · cs`.
#[derive(Clone, Copy)]
struct View<'a> {
    data: &'a [f32],
    rs: usize,
    cs: usize,
}

impl<'a> View<'a> {
    fn new(data: &'a [f32], rs: usize, cs: usize) -> Self {
        Self { data, rs, cs }
    }

    /// The transpose.
    fn t(self) -> Self {
        Self {
            data: self.data,
            rs: self.cs,
            cs: self.rs,
        }
    }
}

/// `c = accumulate·c + a b` with `a [m, k]`, `b [k, n]` as views and `c [m, n]`
/// by its strides in the caller's buffer (element `(i, j)` at `i · c_rs + j · c_cs`).
struct Problem<'a> {
    a: View<'a>,
    b: View<'a>,
    c_rs: usize,
    c_cs: usize,
    m: usize,
    k: usize,
    n: usize,
    accumulate: bool,
}

/// Scratch reused across calls on a thread: the panels of `b` that are packed, the
/// last rows of `a` of a chunk, and the part of `c` that a tile at an edge (or a
/// strip of them, or a transposed `c`) writes first.
#[derive(Default)]
struct Packs {
    b: Vec<f32>,
    /// Per panel of the call: `None` read in place, else its offset in `b`.
    panels: Vec<Option<usize>>,
    a_edge: Vec<f32>,
    c_edge: Vec<f32>,
}

thread_local! {
    static PACKS: RefCell<Packs> = RefCell::new(Packs::default());
}

/// `k` per pass over the tiles: a `[KC, NR]` panel of `b` and `MR` rows of `a` over
/// `KC` stay in L1/L2. Each element's sum carries over between passes in `c` itself,
/// so the blocking does not change the order.
const KC: usize = 256;

/// A microkernel, [`kernel`] compiled for one instruction set and tile shape:
/// `(tile shape, a, a_rs, a_cs, blocks, panel, its row stride, kc, c, c_rs, from_c)`,
/// its contract [`kernel`]'s. (The first, of no size, ties `MR` and `NR` to the type.)
type Kernel<const MR: usize, const NR: usize> = unsafe fn(
    [[(); NR]; MR],
    *const f32,
    usize,
    usize,
    usize,
    *const f32,
    usize,
    usize,
    *mut f32,
    usize,
    bool,
);

/// Rows of `a` per pass over `b`'s panels: with `KC` of `k`, `MC · KC` floats of `a`
/// stay in L2 while every panel streams past them, instead of all of `a` streaming
/// once per panel. A multiple of every kernel's `MR` (1, 4, 6, 8).
const MC: usize = 192;

/// The product through the tile shape that suits it: one column (`n = 1`: a
/// one-output layer, `MR` rows side by side), one row (`m = 1`: wide in `n`), else
/// the wide tiles. Each element's chain is the same whatever the shape.
///
/// Safety: the CPU runs the instruction set of the three kernels.
unsafe fn shaped<const MR: usize, const NR: usize, const NW: usize, const MCOL: usize>(
    p: &Problem,
    c: &mut [f32],
    packs: &mut Packs,
    wide: Kernel<MR, NR>,
    row: Kernel<1, NW>,
    column: Kernel<MCOL, 1>,
) {
    // SAFETY: the caller's contract.
    unsafe {
        if p.n == 1 {
            run(p, c, packs, column)
        } else if p.m == 1 {
            run(p, c, packs, row)
        } else {
            run(p, c, packs, wide)
        }
    }
}

/// Packs panel `jb` of `b` (its `NR` columns from `jb · NR`, over all of `k`) into
/// `into` (`[k, NR]`, zeros past `n`), reading along `b`'s contiguous dimension.
fn pack<const NR: usize>(p: &Problem, jb: usize, into: &mut Vec<f32>) {
    let (k, n, b) = (p.k, p.n, p.b);
    let (j0, cols) = (jb * NR, NR.min(n - jb * NR));
    let start = into.len();
    into.resize(start + NR * k, 0.0);
    let dst = &mut into[start..];
    if b.cs == 1 {
        for (q, row) in dst.chunks_exact_mut(NR).enumerate() {
            let src = q * b.rs + j0;
            row[..cols].copy_from_slice(&b.data[src..src + cols]);
        }
    } else {
        for j in 0..cols {
            let src = (j0 + j) * b.cs;
            for (q, v) in dst.iter_mut().skip(j).step_by(NR).enumerate() {
                *v = b.data[src + q * b.rs];
            }
        }
    }
}

/// The whole product, `MR × NR` tiles at a time through `kern`: for each pass of
/// `KC` over `k` and each chunk of `MC` rows, every panel; the chunk's full blocks of
/// `MR` rows in one call of `kern`, its last rows (fewer than `MR`) through scratch.
/// A panel is read in place where `b`'s rows are contiguous, the panel whole and the
/// rows few, else packed once per call.
///
/// Safety: the CPU runs `kern`'s instruction set.
unsafe fn run<const MR: usize, const NR: usize>(
    p: &Problem,
    c: &mut [f32],
    packs: &mut Packs,
    kern: Kernel<MR, NR>,
) {
    let (m, k, n, a) = (p.m, p.k, p.n, p.a);
    let Packs {
        b: packed,
        panels,
        a_edge,
        c_edge,
    } = packs;
    // Each panel: in place (`None`: from column jb · NR of `b`, row stride `b.rs`)
    // or its offset in `packed` (row stride `NR`). In place only for a product of few
    // rows: a panel is read once per block of `MR` rows, and read in place its rows
    // (often a power-of-two stride apart) map to a few L1 sets and evict each other,
    // which packing costs less than from the second block on.
    packed.clear();
    let in_place = p.b.cs == 1 && m <= 2 * MR;
    panels.clear();
    panels.extend((0..n.div_ceil(NR)).map(|jb| {
        if in_place && (jb + 1) * NR <= n {
            None
        } else {
            let at = packed.len();
            pack::<NR>(p, jb, packed);
            Some(at)
        }
    }));
    for k0 in (0..k).step_by(KC) {
        let kc = KC.min(k - k0);
        let from_c = p.accumulate || k0 > 0;
        for i0 in (0..m).step_by(MC) {
            let i1 = (i0 + MC).min(m);
            let full = (i1 - i0) / MR;
            let rest = (i1 - i0) % MR;
            if rest > 0 {
                // The chunk's last rows of `a` over this pass, zeros past `m`.
                a_edge.clear();
                a_edge.resize(kc * MR, 0.0);
                for (q, dst) in a_edge.chunks_exact_mut(MR).enumerate() {
                    for (i, v) in dst.iter_mut().enumerate().take(rest) {
                        *v = a.data[(i1 - rest + i) * a.rs + (k0 + q) * a.cs];
                    }
                }
            }
            for (jb, &panel) in panels.iter().enumerate() {
                let (data, at, rs) = match panel {
                    None => (p.b.data, jb * NR, p.b.rs),
                    Some(at) => (&packed[..], at, NR),
                };
                // Every panel element the kernel reads, checked once.
                assert!(
                    at + (k0 + kc - 1) * rs + NR <= data.len(),
                    "matmul: b range"
                );
                // SAFETY: in range (above).
                let panel = unsafe { data.as_ptr().add(at + k0 * rs) };
                let (j0, cols) = (jb * NR, NR.min(n - jb * NR));
                if full > 0 {
                    let rows = (i0, full * MR);
                    // In place where the panel is whole and `c` row-major; else into
                    // a strip of scratch, copied back.
                    let strip = cols < NR || p.c_cs != 1;
                    if strip {
                        c_edge.clear();
                        c_edge.resize(full * MR * NR, 0.0);
                        if from_c {
                            copy_in(p, c, c_edge, NR, rows, (j0, cols));
                        }
                    }
                    let (c_at, c_rs) = if strip {
                        (c_edge.as_mut_ptr(), NR)
                    } else {
                        let first = i0 * p.c_rs + j0;
                        // Every index of `c` the kernel writes, checked once.
                        assert!(
                            first + (full * MR - 1) * p.c_rs + NR <= c.len(),
                            "matmul: c range"
                        );
                        // SAFETY: in range (above).
                        (unsafe { c.as_mut_ptr().add(first) }, p.c_rs)
                    };
                    // Every index of `a` the kernel reads, checked once.
                    let a_last = (i0 + full * MR - 1) * a.rs + (k0 + kc - 1) * a.cs;
                    assert!(a_last < a.data.len(), "matmul: a range");
                    // SAFETY: the indices are in range (above); the CPU runs `kern`.
                    unsafe {
                        kern(
                            [[(); NR]; MR],
                            a.data.as_ptr().add(i0 * a.rs + k0 * a.cs),
                            a.rs,
                            a.cs,
                            full,
                            panel,
                            rs,
                            kc,
                            c_at,
                            c_rs,
                            from_c,
                        )
                    };
                    if strip {
                        copy_out(p, c, c_edge, NR, rows, (j0, cols));
                    }
                }
                if rest > 0 {
                    let rows = (i1 - rest, rest);
                    c_edge.clear();
                    c_edge.resize(MR * NR, 0.0);
                    if from_c {
                        copy_in(p, c, c_edge, NR, rows, (j0, cols));
                    }
                    // SAFETY: the scratch holds `kc` rows of `MR` (read as `a` with
                    // strides 1 and `MR`) and `MR` rows of `NR`; the CPU runs `kern`.
                    unsafe {
                        kern(
                            [[(); NR]; MR],
                            a_edge.as_ptr(),
                            1,
                            MR,
                            1,
                            panel,
                            rs,
                            kc,
                            c_edge.as_mut_ptr(),
                            NR,
                            from_c,
                        )
                    };
                    copy_out(p, c, c_edge, NR, rows, (j0, cols));
                }
            }
        }
    }
}

/// Rows `i0..i0 + rows`, columns `j0..j0 + cols` of `c` into `scratch` (rows `width`
/// apart, from its start).
fn copy_in(
    p: &Problem,
    c: &[f32],
    scratch: &mut [f32],
    width: usize,
    (i0, rows): (usize, usize),
    (j0, cols): (usize, usize),
) {
    for (i, dst) in scratch.chunks_exact_mut(width).enumerate().take(rows) {
        let at = (i0 + i) * p.c_rs + j0 * p.c_cs;
        if p.c_cs == 1 {
            dst[..cols].copy_from_slice(&c[at..at + cols]);
        } else {
            for (j, v) in dst[..cols].iter_mut().enumerate() {
                *v = c[at + j * p.c_cs];
            }
        }
    }
}

/// [`copy_in`] back: the scratch's sums into their place in `c`.
fn copy_out(
    p: &Problem,
    c: &mut [f32],
    scratch: &[f32],
    width: usize,
    (i0, rows): (usize, usize),
    (j0, cols): (usize, usize),
) {
    for (i, src) in scratch.chunks_exact(width).enumerate().take(rows) {
        let at = (i0 + i) * p.c_rs + j0 * p.c_cs;
        if p.c_cs == 1 {
            c[at..at + cols].copy_from_slice(&src[..cols]);
        } else {
            for (j, &v) in src[..cols].iter().enumerate() {
                c[at + j * p.c_cs] = v;
            }
        }
    }
}

/// The microkernel: `blocks` blocks of `MR` rows, one after the other. In each,
/// `c[i, j]` (rows `c_rs` apart, `NR` contiguous) starts from itself (`from_c`) or
/// 0 and takes one multiply-add per row `q < kc` of `panel` (`NR` contiguous, rows
/// `panel_rs` apart), in order, with `a[i, q]` at `i · a_rs + q · a_cs` (block `b`
/// starts `b · MR` rows further in `a` and `c`). The sums
/// are a local array indexed only by constants (every loop here on them has a
/// constant trip count), so that they stay in registers; a variable bound or a
/// whole-array copy would keep them in memory, stored at every multiply-add.
///
/// Safety: every such element of `a` and `panel` is readable and of `c` writable.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
unsafe fn kernel<const MR: usize, const NR: usize>(
    a: *const f32,
    a_rs: usize,
    a_cs: usize,
    blocks: usize,
    panel: *const f32,
    panel_rs: usize,
    kc: usize,
    c: *mut f32,
    c_rs: usize,
    from_c: bool,
) {
    // SAFETY: the caller's contract.
    unsafe {
        for blk in 0..blocks {
            let a = a.add(blk * MR * a_rs);
            let c = c.add(blk * MR * c_rs);
            let mut acc = [[0.0f32; NR]; MR];
            if from_c {
                for (i, row) in acc.iter_mut().enumerate() {
                    for (j, v) in row.iter_mut().enumerate() {
                        *v = *c.add(i * c_rs + j);
                    }
                }
            }
            for q in 0..kc {
                let b = &*panel.add(q * panel_rs).cast::<[f32; NR]>();
                for (i, row) in acc.iter_mut().enumerate() {
                    let av = *a.add(i * a_rs + q * a_cs);
                    for (v, &bv) in row.iter_mut().zip(b) {
                        *v = av.mul_add(bv, *v);
                    }
                }
            }
            for (i, row) in acc.iter().enumerate() {
                for (j, &v) in row.iter().enumerate() {
                    *c.add(i * c_rs + j) = v;
                }
            }
        }
    }
}

mod kernels {
    //! [`super::kernel`] compiled for each instruction set and tile shape: wide tiles
    //! that fit the registers (12 sums of 16 registers of AVX2's 8 lanes, 12 of 32 of
    //! AVX-512's 16), one row wide in `n` (8 registers of sums), one column of 8 rows.
    //! Each is its own function, never inlined: optimized apart from its caller, the
    //! sums stay in registers (inlined into the driver, they spilled to memory and the
    //! loop ran scalar). Safety of each: [`super::kernel`]'s, and the CPU runs the
    //! instruction set.
    #![allow(clippy::missing_safety_doc, clippy::too_many_arguments)]

    macro_rules! copy {
        ($(#[$attr:meta])* $name:ident, $mr:literal, $nr:literal) => {
            $(#[$attr])*
            #[inline(never)]
            pub(super) unsafe fn $name(
                _: [[(); $nr]; $mr],
                a: *const f32,
                a_rs: usize,
                a_cs: usize,
                blocks: usize,
                panel: *const f32,
                panel_rs: usize,
                kc: usize,
                c: *mut f32,
                c_rs: usize,
                from_c: bool,
            ) {
                // SAFETY: the caller's contract.
                unsafe {
                    super::kernel::<$mr, $nr>(
                        a, a_rs, a_cs, blocks, panel, panel_rs, kc, c, c_rs, from_c,
                    )
                }
            }
        };
    }

    copy!(portable_wide, 4, 4);
    copy!(portable_row, 1, 8);
    copy!(portable_column, 8, 1);
    copy!(
        #[cfg(target_arch = "x86_64")]
        #[target_feature(enable = "avx2,fma")]
        avx2_wide,
        6,
        16
    );
    copy!(
        #[cfg(target_arch = "x86_64")]
        #[target_feature(enable = "avx2,fma")]
        avx2_row,
        1,
        64
    );
    copy!(
        #[cfg(target_arch = "x86_64")]
        #[target_feature(enable = "avx2,fma")]
        avx2_column,
        8,
        1
    );
    copy!(
        #[cfg(target_arch = "x86_64")]
        #[target_feature(enable = "avx512f,fma")]
        avx512_wide,
        6,
        32
    );
    copy!(
        #[cfg(target_arch = "x86_64")]
        #[target_feature(enable = "avx512f,fma")]
        avx512_row,
        1,
        128
    );
    copy!(
        #[cfg(target_arch = "x86_64")]
        #[target_feature(enable = "avx512f,fma")]
        avx512_column,
        8,
        1
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The order the module promises, written out: one `mul_add` chain per element.
    #[allow(clippy::too_many_arguments)]
    fn chain(
        c0: &[f32],
        a: &[f32],
        ta: Trans,
        b: &[f32],
        tb: Trans,
        m: usize,
        k: usize,
        n: usize,
        accumulate: bool,
    ) -> Vec<f32> {
        let at = |i: usize, p: usize| {
            if ta == Trans::No {
                a[i * k + p]
            } else {
                a[p * m + i]
            }
        };
        let bt = |p: usize, j: usize| {
            if tb == Trans::No {
                b[p * n + j]
            } else {
                b[j * k + p]
            }
        };
        let mut c = vec![0.0; m * n];
        for i in 0..m {
            for j in 0..n {
                let mut v = if accumulate { c0[i * n + j] } else { 0.0 };
                for p in 0..k {
                    v = at(i, p).mul_add(bt(p, j), v);
                }
                c[i * n + j] = v;
            }
        }
        c
    }

    fn data(len: usize, seed: f32) -> Vec<f32> {
        (0..len)
            .map(|i| ((i as f32 + seed) * 0.37).sin() * 1.7)
            .collect()
    }

    /// Every copy this CPU runs gives the chain's numbers bit for bit, for every
    /// transpose, from 0 and accumulating, on shapes with edge tiles in m, n and k
    /// (k past one KC pass), through the one-column and one-row kernels, and the
    /// transposed orientation of narrow outputs (with `ta` transposed).
    #[test]
    fn every_copy_sums_in_the_documented_order() {
        let shapes = [
            (7, 5, 3),
            (1, 11, 64),
            (2000, 11, 64),
            (64, 600, 1),
            (13, 300, 37),
            (40, 1, 8),
            (3, 2, 1),
            (9, 300, 1),
            (1, 300, 130),
            (1, 1, 1),
            (128, 2000, 1),
            (256, 700, 3),
            (10, 9, 7),
            // Whole blocks of rows reading `b` in place (6-12 rows), with `c` in
            // place; several row chunks and KC passes at once; k at and past KC
            // multiples; the column kernel past one row chunk; a narrow
            // transposed-`a` product that is not turned around (m ≤ n).
            (6, 9, 16),
            (12, 300, 32),
            (8, 300, 64),
            (4, 1, 16),
            (400, 600, 64),
            (7, 256, 40),
            (5, 257, 33),
            (3, 512, 17),
            (300, 50, 1),
            (3, 9, 5),
        ];
        for (m, k, n) in shapes {
            let a = data(m * k, 1.0);
            let b = data(k * n, 2.0);
            let c0 = data(m * n, 3.0);
            for ta in [Trans::No, Trans::Yes] {
                for tb in [Trans::No, Trans::Yes] {
                    for accumulate in [false, true] {
                        let want = chain(&c0, &a, ta, &b, tb, m, k, n, accumulate);
                        for isa in Isa::ALL.into_iter().filter(|i| i.supported()) {
                            let mut c = c0.clone();
                            matmul_on(isa, &mut c, &a, ta, &b, tb, m, k, n, accumulate);
                            let same = c.iter().zip(&want).all(|(x, y)| x.to_bits() == y.to_bits());
                            assert!(same, "{isa:?} {m}x{k}x{n} {ta:?} {tb:?} acc {accumulate}");
                        }
                    }
                }
            }
        }
    }

    /// Signed zeros, infinities and subnormals take the chain's path in every copy
    /// (NaNs compared as NaNs: their bits are not specified), and nothing past
    /// `c`'s shape is written.
    #[test]
    fn every_copy_agrees_on_zeros_infinities_and_subnormals() {
        let special = [
            0.0,
            -0.0,
            f32::INFINITY,
            f32::MIN_POSITIVE / 4.0,
            -1.5,
            2.0,
            1e30,
        ];
        let pick = |len: usize, step: usize| -> Vec<f32> {
            (0..len)
                .map(|i| special[(i * step + 1) % special.len()])
                .collect()
        };
        let bits = |v: &[f32]| {
            v.iter()
                .map(|x| if x.is_nan() { u32::MAX } else { x.to_bits() })
                .collect::<Vec<_>>()
        };
        for (m, k, n) in [(13, 9, 37), (9, 300, 1), (40, 7, 3)] {
            let (a, b, c0) = (pick(m * k, 3), pick(k * n, 5), pick(m * n, 2));
            for ta in [Trans::No, Trans::Yes] {
                for accumulate in [false, true] {
                    let want = chain(&c0, &a, ta, &b, Trans::No, m, k, n, accumulate);
                    for isa in Isa::ALL.into_iter().filter(|i| i.supported()) {
                        let mut c = c0.clone();
                        c.extend([42.0; 3]);
                        matmul_on(isa, &mut c, &a, ta, &b, Trans::No, m, k, n, accumulate);
                        assert_eq!(bits(&c[..m * n]), bits(&want), "{isa:?} {m}x{k}x{n} {ta:?}");
                        assert_eq!(c[m * n..], [42.0; 3], "{isa:?}: past the shape");
                    }
                }
            }
        }
    }

    #[test]
    #[should_panic(expected = "matmul: buffer too small")]
    fn a_shape_whose_size_wraps_is_refused() {
        matmul(
            &mut [],
            &[],
            Trans::No,
            &[],
            Trans::No,
            1 << 33,
            1 << 31,
            1 << 33,
            false,
        );
    }

    #[test]
    fn empty_inner_dimension_clears_or_keeps_c() {
        let mut c = vec![5.0; 6];
        matmul(&mut c, &[], Trans::No, &[], Trans::No, 2, 0, 3, true);
        assert_eq!(c, vec![5.0; 6]);
        matmul(&mut c, &[], Trans::No, &[], Trans::No, 2, 0, 3, false);
        assert_eq!(c, vec![0.0; 6]);
    }

    #[test]
    fn a_pinned_copy_must_exist_and_run_here() {
        assert_eq!(Isa::pin(" portable\n"), Ok(Isa::Portable));
        let Err(NnError::Config(e)) = Isa::pin("sse9") else {
            panic!("sse9 accepted");
        };
        assert!(e.contains("expected one of portable, avx2, avx512"), "{e}");
        for isa in Isa::ALL {
            assert_eq!(Isa::pin(isa.name()).is_ok(), isa.supported(), "{isa:?}");
        }
        assert!(Isa::detected().supported());
    }
}
