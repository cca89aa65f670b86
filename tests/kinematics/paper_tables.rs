//! The default geometry reproduces the paper's Table 2 from its Table 1.

use deltafmu::calibration::{calibrate, read_pairs, CalibrationOptions};
use deltafmu::geometry::Geometry;
use deltafmu::kinematics::{forward, inverse, Joints, Point};

const TABLE: [(&str, [f64; 3], [f64; 3]); 5] = [
    ("R0", [0.0, 0.0, -276.0], [-16.61, -16.61, -16.61]),
    ("R1", [0.0, 82.0, -320.0], [26.76, -15.71, 26.76]),
    ("R2", [0.0, 82.0, -373.5], [45.69, 10.65, 45.69]),
    ("R3", [0.0, -25.0, -320.0], [3.38, 16.06, 3.38]),
    ("R4", [0.0, -25.0, -373.5], [26.18, 36.39, 26.18]),
];

#[test]
fn ik_of_table1_reproduces_table2_within_half_a_degree() {
    let g = Geometry::default();
    let mut worst: f64 = 0.0;
    for (node, p_mm, q_deg) in TABLE {
        let p = Point::new(p_mm[0], p_mm[1], p_mm[2]) / 1000.0;
        let q = inverse(&g, &p).unwrap_or_else(|e| panic!("{node}: {e}"));
        for arm in 0..3 {
            let err = (q[arm].to_degrees() - q_deg[arm]).abs();
            worst = worst.max(err);
            assert!(
                err < 0.5,
                "{node} arm {}: {} vs {}",
                arm + 1,
                q[arm].to_degrees(),
                q_deg[arm]
            );
        }
        let back = forward(&g, &q).unwrap();
        assert!((back - p).norm() < 1e-9);
    }
    // Table 2 is not exactly consistent with any single geometry (docs/method.md §11): no geometry
    // does better than the least-squares fit of the 15 angles. The shipped default is that fit
    // rounded to 0.1 mm, which may cost a little more (bound below).
    let samples = read_pairs(concat!(env!("CARGO_MANIFEST_DIR"), "/data/paper_table.csv")).unwrap();
    let fit = calibrate(&g, &samples, &CalibrationOptions::default()).unwrap();
    let optimum = fit.worst_rad.to_degrees();
    println!("worst residual: default geometry {worst:.4} deg, least-squares fit {optimum:.4} deg");
    assert!(worst > 0.1, "worst {worst}");
    // Rounding each of R-r, D+d, L1, L2 by at most 0.05 mm moves an angle by at most
    // 0.05 mm / (L1 sin(angle between arm and rod)) ~ 0.04 deg each near these poses; their
    // combined effect on the worst residual is bounded here by 0.06 deg.
    assert!(
        worst <= optimum + 0.06,
        "default geometry worst {worst:.4} deg vs fit {optimum:.4} deg"
    );
}

#[test]
fn fk_of_table2_lands_near_table1() {
    // The inverse check: FK of the published angles comes within a few mm.
    let g = Geometry::default();
    for (node, p_mm, q_deg) in TABLE {
        let q = Joints::new(q_deg[0], q_deg[1], q_deg[2]).map(f64::to_radians);
        let p = forward(&g, &q).unwrap() * 1000.0;
        let err = (p - Point::new(p_mm[0], p_mm[1], p_mm[2])).norm();
        assert!(err < 3.0, "{node}: FK {p:?} is {err} mm from Table 1");
    }
}
