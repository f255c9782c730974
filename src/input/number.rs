//! Real numbers as the program's messages write them, so that a value a user typed reads
//! back as they would recognise it.

/// A real number as a message shows it: as written for everyday magnitudes, in scientific
/// notation when very large or very small (never a 300-digit integer).
pub fn number(value: f64) -> String {
    let a = value.abs();
    if value.is_finite() && a != 0.0 && !(1e-4..1e7).contains(&a) {
        format!("{value:e}")
    } else {
        value.to_string()
    }
}
