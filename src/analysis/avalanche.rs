//! Avalanche sizes (placeholder until the full module lands).

/// `N_A` between two rest states: discs that moved farther than `threshold`.
pub fn avalanche_size(prev: &[[f32; 2]], next: &[[f32; 2]], threshold: f64) -> u32 {
    let t2 = threshold * threshold;
    prev.iter()
        .zip(next)
        .filter(|(a, b)| {
            let dx = (b[0] - a[0]) as f64;
            let dy = (b[1] - a[1]) as f64;
            dx * dx + dy * dy > t2
        })
        .count() as u32
}
