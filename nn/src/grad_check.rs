//! Test support: analytic gradients checked against central finite differences (the
//! tests of every crate with a backward pass use it).

/// Checks `analytic` (`[x.len()]`), the gradient of `loss` at `x`, entry by entry
/// against `(loss(x + eps·e_i) − loss(x − eps·e_i)) / 2·eps`; `x` is left as it was.
///
/// # Panics
/// On the first entry off by more than `tol · (1 + |fd|)`, naming `what`, the entry
/// and both values; if the lengths differ.
pub fn assert_gradient(
    what: &str,
    x: &mut [f32],
    analytic: &[f32],
    eps: f32,
    tol: f64,
    mut loss: impl FnMut(&[f32]) -> f64,
) {
    assert_eq!(x.len(), analytic.len(), "{what}: gradient length");
    for i in 0..x.len() {
        let v = x[i];
        x[i] = v + eps;
        let up = loss(x);
        x[i] = v - eps;
        let down = loss(x);
        x[i] = v;
        let fd = (up - down) / (2.0 * eps as f64);
        let g = analytic[i] as f64;
        assert!(
            (fd - g).abs() < tol * (1.0 + fd.abs()),
            "{what} {i}: finite difference {fd} vs analytic {g}"
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_right_gradient_passes_and_a_wrong_one_fails() {
        let f = |x: &[f32]| x.iter().map(|&v| (v as f64).powi(3)).sum::<f64>();
        let mut x = vec![0.5f32, -1.0, 2.0];
        let right: Vec<f32> = x.iter().map(|v| 3.0 * v * v).collect();
        assert_gradient("cube", &mut x, &right, 1e-3, 1e-3, f);
        assert_eq!(x, [0.5, -1.0, 2.0]);
        let mut wrong = right.clone();
        wrong[1] *= 1.1;
        let failed = std::panic::catch_unwind(move || {
            assert_gradient("cube", &mut x, &wrong, 1e-3, 1e-3, f);
        });
        assert!(failed.is_err());
    }
}
