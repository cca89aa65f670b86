//! Unit conversions used at the CLI boundary (the library is SI throughout).

/// Millimetres per metre.
pub const MM_PER_M: f64 = 1000.0;

/// Metres from millimetres.
pub fn mm_to_m(mm: f64) -> f64 {
    mm / MM_PER_M
}

/// Millimetres from metres.
pub fn m_to_mm(m: f64) -> f64 {
    m * MM_PER_M
}

/// Radians from degrees.
pub fn deg_to_rad(deg: f64) -> f64 {
    deg.to_radians()
}

/// Degrees from radians.
pub fn rad_to_deg(rad: f64) -> f64 {
    rad.to_degrees()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trips() {
        assert_eq!(m_to_mm(mm_to_m(373.5)), 373.5);
        assert!((rad_to_deg(deg_to_rad(45.69)) - 45.69).abs() < 1e-12);
        assert!((deg_to_rad(180.0) - std::f64::consts::PI).abs() < 1e-15);
    }
}
