//! One layer's forward pass `out = act(x W + b)` in one pass over the output.
//!
//! The networks here are small (widths 1–256) and evaluated many at a time (hundreds
//! of ensemble members per reward query). For those shapes a general GEMM spends much
//! of its time outside the multiply-adds: it packs both operands on every call, its
//! edge kernels handle the narrow inputs (3–40 features) and outputs (1–32) poorly,
//! and the bias and activation need a second trip through the output. This kernel
//! reads `W` as stored (a 64-column slice of it stays in L1 while a block of rows
//! streams past), keeps a `[rows, 64]` block of sums in registers, and adds the bias
//! and applies the activation before the single store.
//!
//! It is compiled for AVX-512 and chosen at run time where the CPU has it; elsewhere,
//! and for shapes it does not cover (outputs that are not a multiple of 8 wide, except
//! 1; very large layers), [`dense`] falls back to [`matmul`] plus
//! [`Activation::forward_with_bias`]. Results agree with the fallback to rounding
//! (the sums run in another order), not bit for bit.
#![allow(unsafe_code)]

use crate::{Activation, NnError, Trans, matmul};

/// Rows of `x` handled per pass over `W`'s column blocks (bounds the rows' working
/// set to `[ROW_CHUNK, k]`, L2-resident, while a column block of `W` stays in L1).
const ROW_CHUNK: usize = 192;

/// Largest `k · n` the kernel takes: beyond it `W` does not stay in cache and the
/// packing GEMM wins.
const MAX_WEIGHTS: usize = 512 * 512;

/// `out [rows, n] = act(x [rows, k] · w [k, n] + b [n])`, all row-major.
///
/// Lays `w` out for the kernel on every call (a copy of `k · n` floats, small next to
/// the `rows · k · n` multiply-adds of a training batch); a network evaluated many
/// times with the same weights keeps a [`DenseLayer`] instead.
///
/// # Panics
/// If a buffer is shorter than its shape (a programming error in this crate; callers
/// size buffers from the network's shape).
#[allow(clippy::too_many_arguments)]
pub fn dense(
    x: &[f32],
    rows: usize,
    w: &[f32],
    k: usize,
    n: usize,
    b: &[f32],
    act: Activation,
    out: &mut [f32],
) {
    check(x, rows, w, k, n, b, out);
    if !kernel(k, n) {
        return dense_fallback(x, rows, w, k, n, b, act, out);
    }
    if single_panel(n) {
        // SAFETY: `kernel` detected AVX-512F; `check` bounds every access; a single
        // column block's panel is `w` itself.
        return unsafe { avx512::dense(x, rows, w, k, n, b, act, out, &[]) };
    }
    let mut panels = PANELS.take();
    pack(&w[..k * n], n, &mut panels);
    // SAFETY: as above; `panels` holds `w` in panel layout.
    unsafe { avx512::dense(x, rows, &panels, k, n, b, act, out, &[]) };
    PANELS.set(panels);
}

thread_local! {
    /// [`dense`]'s reusable panel buffer.
    static PANELS: std::cell::RefCell<Vec<f32>> = const { std::cell::RefCell::new(Vec::new()) };
}

/// A layer `x → act(x W + b)` with its weights laid out once for the kernel: what a
/// frozen network (a served reward ensemble) evaluates many times.
#[derive(Debug, Clone, PartialEq)]
pub struct DenseLayer {
    k: usize,
    n: usize,
    act: Activation,
    /// `W` in panel layout where the kernel runs, else as given (`[k, n]`).
    w: Vec<f32>,
    b: Vec<f32>,
}

impl DenseLayer {
    /// The layer of `w` (`[k, n]`, row-major) and `b` (`[n]`).
    pub fn new(w: &[f32], k: usize, n: usize, b: &[f32], act: Activation) -> Result<Self, NnError> {
        if w.len() != k * n || b.len() != n || k == 0 || n == 0 {
            return Err(NnError::Shape(format!(
                "dense layer [{k}, {n}] with {} weights and {} biases",
                w.len(),
                b.len()
            )));
        }
        let mut packed = Vec::new();
        if kernel(k, n) {
            pack(w, n, &mut packed);
        } else {
            packed.extend_from_slice(w);
        }
        Ok(Self {
            k,
            n,
            act,
            w: packed,
            b: b.to_vec(),
        })
    }

    /// Input width `k`.
    pub fn input_dim(&self) -> usize {
        self.k
    }

    /// Output width `n`.
    pub fn output_dim(&self) -> usize {
        self.n
    }

    /// The weights as the kernel reads them (for a caller's `next`).
    pub fn weights(&self) -> &[f32] {
        &self.w
    }

    /// `out [rows, n] = act(x [rows, k] W + b)`; `next` is memory the caller reads
    /// right after (the next layer's [`DenseLayer::weights`]), pulled into L2 while
    /// this layer computes (`&[]` for none).
    ///
    /// # Panics
    /// If `x` or `out` is shorter than its shape.
    pub fn forward(&self, x: &[f32], rows: usize, out: &mut [f32], next: &[f32]) {
        let (k, n) = (self.k, self.n);
        check(x, rows, &self.w, k, n, &self.b, out);
        if kernel(k, n) {
            // SAFETY: `kernel` detected AVX-512F; `check` bounds every access; `w` was
            // packed by `new` (the CPU does not change between calls).
            unsafe { avx512::dense(x, rows, &self.w, k, n, &self.b, self.act, out, next) };
        } else {
            dense_fallback(x, rows, &self.w, k, n, &self.b, self.act, out);
        }
    }
}

fn check(x: &[f32], rows: usize, w: &[f32], k: usize, n: usize, b: &[f32], out: &[f32]) {
    assert!(
        x.len() >= rows * k && w.len() >= k * n && b.len() >= n && out.len() >= rows * n,
        "dense: buffer too small"
    );
}

/// Whether the fused kernel runs a `[k, n]` layer on this CPU.
fn kernel(k: usize, n: usize) -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        k > 0
            && (n == 1 || n.is_multiple_of(8))
            && k * n <= MAX_WEIGHTS
            && std::is_x86_feature_detected!("avx512f")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// The column blocks `(first column, width)` of an `n`-wide output (`n` a multiple of
/// 8, or 1): 64 wide while they fit (4 rows of 4 registers of sums), then 32, 16, 8.
fn blocks_of(n: usize) -> impl Iterator<Item = (usize, usize)> {
    let mut c0 = 0;
    std::iter::from_fn(move || {
        let c = [64, 32, 16, 8, 1].into_iter().find(|&c| n - c0 >= c)?;
        c0 += c;
        Some((c0 - c, c))
    })
}

/// Whether `n` columns are one block, whose panel is `W` itself.
fn single_panel(n: usize) -> bool {
    blocks_of(n).count() == 1
}

/// `w` (`[k, n]`) in panel layout: each column block `(c0, c)` as one contiguous
/// `[k, c]` panel starting at `c0 · k`. Read in place, `W`'s rows (a power-of-two
/// stride apart) map to a few L1 sets and evict each other.
fn pack(w: &[f32], n: usize, into: &mut Vec<f32>) {
    into.clear();
    for (c0, c) in blocks_of(n) {
        for row in w.chunks_exact(n) {
            into.extend_from_slice(&row[c0..c0 + c]);
        }
    }
}

/// The general path: a GEMM, then bias and activation in one pass.
#[allow(clippy::too_many_arguments)]
fn dense_fallback(
    x: &[f32],
    rows: usize,
    w: &[f32],
    k: usize,
    n: usize,
    b: &[f32],
    act: Activation,
    out: &mut [f32],
) {
    let out = &mut out[..rows * n];
    matmul(out, x, Trans::No, w, Trans::No, rows, k, n, false);
    act.forward_with_bias(out, &b[..n]);
}

#[cfg(target_arch = "x86_64")]
mod avx512 {
    //! The kernel, written as plain loops over fixed-size blocks: compiled with
    //! AVX-512 enabled, each `[f32; 16]` row of a block becomes one register and the
    //! multiply-adds become `vfmadd`.
    use super::blocks_of;
    use crate::Activation;

    /// See [`super::dense`]. Safety: the CPU has AVX-512F, and the buffers hold their
    /// shapes (`x [rows, k]`, `w [k, n]` in panel layout, `b [n]`, `out [rows, n]`);
    /// `n` is 1 or a multiple of 8. `next` is prefetched into L2 along the way.
    #[target_feature(enable = "avx512f,fma")]
    #[allow(clippy::too_many_arguments)]
    pub(super) unsafe fn dense(
        x: &[f32],
        rows: usize,
        w: &[f32],
        k: usize,
        n: usize,
        b: &[f32],
        act: Activation,
        out: &mut [f32],
        next: &[f32],
    ) {
        let (x, w, b, out) = (x.as_ptr(), w.as_ptr(), b.as_ptr(), out.as_mut_ptr());
        // `next` in equal parts, one per pass over a column block.
        let passes = rows.div_ceil(super::ROW_CHUNK) * blocks_of(n).count();
        let mut parts = next.chunks(next.len().div_ceil(passes.max(1)).max(1));
        for r0 in (0..rows).step_by(super::ROW_CHUNK) {
            let r1 = (r0 + super::ROW_CHUNK).min(rows);
            for (c0, c) in blocks_of(n) {
                let pf = Prefetch::new(parts.next().unwrap_or(&[]));
                // SAFETY: rows r0..r1 and columns c0..c0 + c are inside the shapes the
                // caller guarantees; the panel of block c0 starts at c0 · k.
                unsafe {
                    let p = w.add(c0 * k);
                    match c {
                        64 => blocks::<6, 64>(x, r0, r1, p, k, n, c0, b, act, out, pf),
                        32 => blocks::<4, 32>(x, r0, r1, p, k, n, c0, b, act, out, pf),
                        16 => blocks::<8, 16>(x, r0, r1, p, k, n, c0, b, act, out, pf),
                        8 => blocks::<8, 8>(x, r0, r1, p, k, n, c0, b, act, out, pf),
                        _ => {
                            pf.issue_all();
                            column(x, r0, r1, p, k, *b, act, out)
                        }
                    }
                }
            }
        }
    }

    /// Cache lines to pull into L2 while a kernel computes: the weights the caller
    /// reads next. Read cold, each panel's first pass over the rows would wait on
    /// memory (an ensemble's weights, 245 kB per DARL member, are far larger than L2);
    /// a few prefetches per block of rows hide that behind the multiply-adds.
    struct Prefetch {
        at: *const u8,
        end: *const u8,
    }

    impl Prefetch {
        const LINE: usize = 64;

        fn new(mem: &[f32]) -> Self {
            let r = mem.as_ptr_range();
            Self {
                at: r.start.cast(),
                end: r.end.cast(),
            }
        }

        /// Lines left (`at` may have passed `end` by less than a line).
        fn lines(&self) -> usize {
            (self.end as usize)
                .saturating_sub(self.at as usize)
                .div_ceil(Self::LINE)
        }

        /// Prefetches the next `lines` lines (fewer at the end).
        #[inline(always)]
        fn issue(&mut self, lines: usize) {
            use std::arch::x86_64::{_MM_HINT_T1, _mm_prefetch};
            for _ in 0..lines {
                if self.at >= self.end {
                    return;
                }
                // SAFETY: a prefetch never faults; `at` stays inside `mem` or one line
                // past its end (`wrapping_add`).
                unsafe { _mm_prefetch::<_MM_HINT_T1>(self.at.cast()) };
                self.at = self.at.wrapping_add(Self::LINE);
            }
        }

        fn issue_all(mut self) {
            self.issue(self.lines());
        }
    }

    /// Columns `c0..c0 + C` of rows `r0..r1`, `R` rows at a time (then one at a time);
    /// `panel` is the `[k, C]` panel of those columns. Not inlined: each block shape
    /// gets its own register allocation (inlined together, the sums spill).
    #[inline(never)]
    #[target_feature(enable = "avx512f,fma")]
    #[allow(clippy::too_many_arguments)]
    unsafe fn blocks<const R: usize, const C: usize>(
        x: *const f32,
        r0: usize,
        r1: usize,
        panel: *const f32,
        k: usize,
        n: usize,
        c0: usize,
        b: *const f32,
        act: Activation,
        out: *mut f32,
        mut pf: Prefetch,
    ) {
        let per_block = pf.lines().div_ceil(((r1 - r0) / R).max(1));
        let mut r = r0;
        // A block of `$rows` rows from row `r`.
        macro_rules! rows {
            ($rows:tt) => {
                block::<$rows, C>(
                    x.add(r * k),
                    panel,
                    k,
                    n,
                    b.add(c0),
                    act,
                    out.add(r * n + c0),
                )
            };
        }
        // SAFETY: see `dense`.
        unsafe {
            while r1 - r >= R {
                pf.issue(per_block);
                rows!(R);
                r += R;
            }
            pf.issue_all();
            // The last rows two at a time where possible: a one-row block has too
            // few independent sums to hide the multiply-add latency.
            while R > 2 && r1 - r >= 2 {
                rows!(2);
                r += 2;
            }
            while r < r1 {
                rows!(1);
                r += 1;
            }
        }
    }

    /// One `[R, C]` block of the output: `x` at its first row (row stride `k`), `w` the
    /// block's `[k, C]` panel, `b` and `out` at its first column (`out`'s row stride `n`).
    #[inline(always)]
    unsafe fn block<const R: usize, const C: usize>(
        x: *const f32,
        w: *const f32,
        k: usize,
        n: usize,
        b: *const f32,
        act: Activation,
        out: *mut f32,
    ) {
        let mut acc = [[0.0f32; C]; R];
        // SAFETY: see `dense`.
        unsafe {
            for row in acc.iter_mut() {
                for (c, a) in row.iter_mut().enumerate() {
                    *a = *b.add(c);
                }
            }
            for p in 0..k {
                let wp = w.add(p * C);
                let mut wv = [0.0f32; C];
                for (c, v) in wv.iter_mut().enumerate() {
                    *v = *wp.add(c);
                }
                for (r, row) in acc.iter_mut().enumerate() {
                    let xv = *x.add(r * k + p);
                    for (a, &v) in row.iter_mut().zip(&wv) {
                        *a = xv.mul_add(v, *a);
                    }
                }
            }
            // ReLU on the registers; the others on the stored block (still in L1),
            // so that no call takes the accumulators' address (which would keep
            // them in memory through the loop above).
            if act == Activation::Relu {
                for row in acc.iter_mut() {
                    for a in row.iter_mut() {
                        *a = a.max(0.0);
                    }
                }
            }
            for (r, row) in acc.iter().enumerate() {
                for (c, &a) in row.iter().enumerate() {
                    *out.add(r * n + c) = a;
                }
            }
            if !matches!(act, Activation::Relu | Activation::Linear) {
                for r in 0..R {
                    act.forward(std::slice::from_raw_parts_mut(out.add(r * n), C));
                }
            }
        }
    }

    /// A one-output layer (`n = 1`): one dot product per row, 16 lanes of `k` at a
    /// time.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    unsafe fn column(
        x: *const f32,
        r0: usize,
        r1: usize,
        w: *const f32,
        k: usize,
        b: f32,
        act: Activation,
        out: *mut f32,
    ) {
        let mut r = r0;
        // SAFETY: see `dense`.
        unsafe {
            while r1 - r >= 4 {
                dots::<4>(x.add(r * k), w, k, b, act, out.add(r));
                r += 4;
            }
            while r < r1 {
                dots::<1>(x.add(r * k), w, k, b, act, out.add(r));
                r += 1;
            }
        }
    }

    /// `R` rows of a one-output layer: `R` independent chains of 16-lane sums (one
    /// chain alone waits on the multiply-add latency). Written with intrinsics: the
    /// plain-loop version vectorizes across the rows instead, badly.
    #[inline]
    #[target_feature(enable = "avx512f")]
    unsafe fn dots<const R: usize>(
        x: *const f32,
        w: *const f32,
        k: usize,
        b: f32,
        act: Activation,
        out: *mut f32,
    ) {
        use std::arch::x86_64::{
            _mm512_fmadd_ps, _mm512_loadu_ps, _mm512_reduce_add_ps, _mm512_setzero_ps,
        };
        let k16 = k - k % 16;
        let mut acc = [_mm512_setzero_ps(); R];
        let mut v = [0.0f32; R];
        // SAFETY: see `dense`: rows 0..R of x and w [k] are in bounds.
        unsafe {
            for p0 in (0..k16).step_by(16) {
                let wv = _mm512_loadu_ps(w.add(p0));
                for (i, a) in acc.iter_mut().enumerate() {
                    *a = _mm512_fmadd_ps(_mm512_loadu_ps(x.add(i * k + p0)), wv, *a);
                }
            }
            for (i, (a, v)) in acc.iter().zip(v.iter_mut()).enumerate() {
                let mut sum = b + _mm512_reduce_add_ps(*a);
                for p in k16..k {
                    sum = (*x.add(i * k + p)).mul_add(*w.add(p), sum);
                }
                *v = sum;
            }
            act.forward(&mut v);
            for (i, &v) in v.iter().enumerate() {
                *out.add(i) = v;
            }
        }
    }
}

#[cfg(not(target_arch = "x86_64"))]
mod avx512 {
    //! No kernel off x86-64: [`super::kernel`] is false there, so this is never called.
    use crate::Activation;

    #[allow(clippy::too_many_arguments)]
    pub(super) unsafe fn dense(
        _: &[f32],
        _: usize,
        _: &[f32],
        _: usize,
        _: usize,
        _: &[f32],
        _: Activation,
        _: &mut [f32],
        _: &[f32],
    ) {
        unreachable!("the dense kernel runs only where `kernel` detected it")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn naive(x: &[f32], rows: usize, w: &[f32], k: usize, n: usize, b: &[f32]) -> Vec<f32> {
        let mut y = vec![0.0f32; rows * n];
        for r in 0..rows {
            for j in 0..n {
                y[r * n + j] = b[j] + (0..k).map(|p| x[r * k + p] * w[p * n + j]).sum::<f32>();
            }
        }
        y
    }

    #[test]
    fn matches_the_naive_layer_for_every_shape_and_activation() {
        // Rows around the block sizes and the row chunk; widths through every column
        // block and both fallbacks (n = 3 is not covered, 520·520 is too large).
        for &(rows, k, n) in &[
            (1, 1, 1),
            (5, 3, 8),
            (7, 11, 128),
            (130, 128, 32),
            (193, 40, 128),
            (9, 128, 1),
            (4, 17, 1),
            (33, 5, 120),
            (6, 64, 3),
            (3, 520, 520),
            (0, 4, 16),
        ] {
            let x: Vec<f32> = (0..rows * k).map(|i| (i as f32 * 0.37).sin()).collect();
            let w: Vec<f32> = (0..k * n).map(|i| (i as f32 * 0.71).cos() * 0.3).collect();
            let b: Vec<f32> = (0..n).map(|j| j as f32 * 0.01 - 0.2).collect();
            let lin = naive(&x, rows, &w, k, n, &b);
            for act in [
                Activation::Relu,
                Activation::Tanh,
                Activation::Sigmoid,
                Activation::Linear,
            ] {
                let mut want = lin.clone();
                act.forward(&mut want);
                let mut got = vec![f32::NAN; rows * n];
                dense(&x, rows, &w, k, n, &b, act, &mut got);
                // `next`, what the layer prefetches: not a whole number of lines.
                let next = vec![0.0f32; 1000];
                let mut frozen = vec![f32::NAN; rows * n];
                DenseLayer::new(&w, k, n, &b, act).expect("layer").forward(
                    &x,
                    rows,
                    &mut frozen,
                    &next,
                );
                assert_eq!(got, frozen, "{rows}x{k}x{n} {act:?}: DenseLayer");
                for (i, (g, e)) in got.iter().zip(&want).enumerate() {
                    let tol = 1e-4 * (1.0 + k as f32).sqrt() * (1.0 + e.abs());
                    assert!(
                        (g - e).abs() <= tol,
                        "{rows}x{k}x{n} {act:?} [{i}]: {g} vs {e}"
                    );
                }
            }
        }
    }

    #[test]
    fn a_layer_of_the_wrong_shape_is_refused() {
        assert!(DenseLayer::new(&[1.0; 6], 2, 3, &[0.0; 3], Activation::Relu).is_ok());
        assert!(DenseLayer::new(&[1.0; 5], 2, 3, &[0.0; 3], Activation::Relu).is_err());
        assert!(DenseLayer::new(&[1.0; 6], 2, 3, &[0.0; 2], Activation::Relu).is_err());
        assert!(DenseLayer::new(&[], 0, 3, &[0.0; 3], Activation::Relu).is_err());
    }
}
