//! The sampled joint table of a planned program, as the paper's Simulink model fed it to Adams
//! through a *From Workspace* block: written as the CSV input table of the FMU's joint commands
//! (`theta_cmd[1..3]`, `magnet`). The master ([`crate::master::simulate`]) interpolates it
//! linearly and passes each command with its slope over the step
//! ([`crate::master::InputTable::slopes`]), so the FMU ramps through every step exactly as
//! From Workspace does; Booleans (the magnet) are held. `scripts/gate_fmpy.py` feeds the same
//! table the same way from Python.

/// A joint table: time (s), three joint angles (rad), magnet on.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct JointTable {
    /// Sample times (s), strictly increasing.
    pub time: Vec<f64>,
    /// Joint angles (rad) per sample.
    pub theta: Vec<[f64; 3]>,
    /// Magnet state per sample.
    pub magnet: Vec<bool>,
}

impl JointTable {
    /// Write as CSV (`time,theta_cmd[1],theta_cmd[2],theta_cmd[3],magnet`,
    /// SI, shortest round-trip number format).
    pub fn to_csv(&self) -> String {
        let mut s = String::from("time,theta_cmd[1],theta_cmd[2],theta_cmd[3],magnet\n");
        for k in 0..self.time.len() {
            let q = self.theta[k];
            s.push_str(&format!(
                "{},{},{},{},{}\n",
                self.time[k],
                q[0],
                q[1],
                q[2],
                u8::from(self.magnet[k])
            ));
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_round_trips_every_value() {
        let t = JointTable {
            time: vec![0.0, 0.01, 0.02],
            theta: vec![[0.1, -0.2, 1.0 / 3.0], [0.1, 0.2, 0.3], [1e-17, 2.5, -0.0]],
            magnet: vec![false, true, false],
        };
        let text = t.to_csv();
        let mut lines = text.lines();
        assert_eq!(
            lines.next(),
            Some("time,theta_cmd[1],theta_cmd[2],theta_cmd[3],magnet")
        );
        for (k, line) in lines.enumerate() {
            let cells: Vec<f64> = line.split(',').map(|c| c.parse().unwrap()).collect();
            assert_eq!(cells[0], t.time[k]);
            for i in 0..3 {
                assert_eq!(cells[i + 1].to_bits(), t.theta[k][i].to_bits());
            }
            assert_eq!(cells[4] != 0.0, t.magnet[k]);
        }
    }
}
