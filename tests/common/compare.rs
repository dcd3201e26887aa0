//! Comparisons of GPU results with their CPU twins.

/// `[[x, y], ...]` → `[x, y, ...]`, to compare vector fields as flat arrays.
pub fn flat(v: &[[f32; 2]]) -> Vec<f32> {
    v.iter().flatten().copied().collect()
}

/// max |gpu − cpu| ≤ rel · max |cpu| (+ a tiny absolute floor for all-zero fields).
pub fn assert_close(what: &str, cpu: &[f32], gpu: &[f32], rel: f32) {
    assert_eq!(cpu.len(), gpu.len(), "{what}: lengths differ");
    let scale = cpu.iter().fold(0.0f32, |m, v| m.max(v.abs()));
    let (mut worst, mut at) = (0.0f32, 0);
    for (k, (a, b)) in cpu.iter().zip(gpu).enumerate() {
        assert!(
            b.is_finite() == a.is_finite(),
            "{what}[{k}]: cpu {a} gpu {b}"
        );
        let d = (a - b).abs();
        if d > worst {
            worst = d;
            at = k;
        }
    }
    let bound = rel * scale + 1e-30;
    println!(
        "{what}: max |gpu - cpu| = {worst:.3e} at {at} (cpu {}, gpu {}), field max {scale:.3e}, bound {bound:.3e}",
        cpu[at], gpu[at]
    );
    assert!(
        worst <= bound,
        "{what}: GPU differs from CPU by {worst:e} > {bound:e}"
    );
}

/// Two scalars (reductions) within `rel` of the larger.
pub fn assert_stat(what: &str, cpu: f32, gpu: f32, rel: f32) {
    println!("{what}: cpu {cpu:e} gpu {gpu:e}");
    assert!(
        (cpu - gpu).abs() <= rel * cpu.abs().max(gpu.abs()) + 1e-30,
        "{what}: cpu {cpu:e} gpu {gpu:e}"
    );
}

/// Distance in units in the last place between two finite f32 of the same sign (0 if equal).
pub fn ulps(a: f32, b: f32) -> u32 {
    if a == b {
        return 0;
    }
    assert!(
        a.is_finite() && b.is_finite(),
        "non-finite value: {a} vs {b}"
    );
    if a.is_sign_negative() != b.is_sign_negative() {
        return u32::MAX;
    }
    a.to_bits().abs_diff(b.to_bits())
}

/// The largest ulp distance between `gpu` and `cpu`, asserted ≤ `tol`.
pub fn max_ulps(name: &str, gpu: &[f32], cpu: &[f32], tol: u32) -> u32 {
    assert_eq!(gpu.len(), cpu.len(), "{name}: lengths differ");
    let mut worst = (0u32, 0usize);
    for k in 0..gpu.len() {
        let d = ulps(gpu[k], cpu[k]);
        if d > worst.0 {
            worst = (d, k);
        }
    }
    let (d, k) = worst;
    assert!(
        d <= tol,
        "{name}[{k}]: GPU {} vs CPU {} differ by {d} ulp (tolerance {tol})",
        gpu[k],
        cpu[k]
    );
    d
}
