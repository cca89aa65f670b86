//! One co-simulation run of an FMU through deltafmu's Rust master
//! ([`crate::master`]), the way the paper's Simulink model drove Adams:
//! either the FMU runs its own program, or a sampled joint table is fed to it
//! as Simulink's *From Workspace* block does.
//!
//! From Workspace feeding, at every communication point `t_k = k h`:
//! the table is interpolated linearly at `t_k` and `t_k + h`
//! (`v = a + (b - a) * ((t - t_a) / (t_b - t_a))` on the interval
//! `t_a <= t < t_b`, held beyond the ends), the value at `t_k` is set as the
//! input and `(v(t_k + h) - v(t_k)) / h` as its first derivative, so the FMU
//! ramps linearly through the step. Booleans (the magnet) are held from the
//! last table row at or before `t_k`. `scripts/gate_fmpy.py` does the same
//! in Python, operation for operation, so both masters feed identical inputs.

use anyhow::{bail, Context};

use crate::master::{Fmu, SimulationResult, StepStatus, Value};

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
    /// Linear interpolation of joint `i` at `t` (module docs), held beyond the ends.
    pub fn theta_at(&self, i: usize, t: f64) -> f64 {
        let n = self.time.len();
        if t <= self.time[0] {
            return self.theta[0][i];
        }
        if t >= self.time[n - 1] {
            return self.theta[n - 1][i];
        }
        // First index with time > t; the interval is [k - 1, k).
        let k = self.time.partition_point(|&x| x <= t);
        let (ta, tb) = (self.time[k - 1], self.time[k]);
        let (a, b) = (self.theta[k - 1][i], self.theta[k][i]);
        a + (b - a) * ((t - ta) / (tb - ta))
    }

    /// The magnet state of the last row at or before `t`.
    pub fn magnet_at(&self, t: f64) -> bool {
        let k = self.time.partition_point(|&x| x <= t);
        self.magnet[k.saturating_sub(1)]
    }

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

/// How a run drives the FMU.
#[derive(Clone, Debug, PartialEq)]
pub enum Drive {
    /// `mode = 1`: the FMU's own program.
    Program,
    /// `mode = 2`: the table through `theta_cmd[1..3]` and `magnet`.
    FromWorkspace(JointTable),
}

/// One run.
#[derive(Clone, Debug, PartialEq)]
pub struct RunSpec {
    /// Instance name.
    pub name: String,
    /// Parameters set before initialisation (by variable name).
    pub parameters: Vec<(String, Value)>,
    /// How the joints are driven.
    pub drive: Drive,
    /// Stop time (s).
    pub stop: f64,
    /// Communication step (s).
    pub step: f64,
}

/// Step `fmu` through `spec`, recording every output at every communication
/// point (including the initial one; Integer and Boolean as numbers). `progress` gets the fraction done (0..=1) now and then.
pub fn run(
    fmu: &Fmu,
    spec: &RunSpec,
    progress: &mut dyn FnMut(f64),
) -> anyhow::Result<SimulationResult> {
    if !(spec.step > 0.0 && spec.step.is_finite() && spec.stop > 0.0 && spec.stop.is_finite()) {
        bail!(
            "invalid run {}: step {} s and stop {} s must be finite and > 0",
            spec.name,
            spec.step,
            spec.stop
        );
    }
    let md = fmu.description().clone();
    let outputs: Vec<_> = md
        .with_causality(crate::cosim::Causality::Output)
        .cloned()
        .collect();
    let mut inst = fmu
        .instantiate(&spec.name, false, true)
        .with_context(|| format!("instantiating {}", spec.name))?;
    inst.setup_experiment(None, 0.0, Some(spec.stop))?;
    let mode = match spec.drive {
        Drive::Program => 1,
        Drive::FromWorkspace(_) => 2,
    };
    inst.set("mode", Value::Integer(mode))?;
    for (name, value) in &spec.parameters {
        inst.set(name, value.clone())
            .with_context(|| format!("setting {name} in {}", spec.name))?;
    }
    let cmd_vrs: Vec<u32> = (1..=3)
        .map(|i| {
            md.variable(&format!("theta_cmd[{i}]"))
                .map(|v| v.value_reference)
                .with_context(|| format!("the FMU has no input theta_cmd[{i}]"))
        })
        .collect::<anyhow::Result<_>>()?;
    let magnet_vr = md.variable("magnet").map(|v| v.value_reference);
    let apply =
        |inst: &mut crate::master::Instance<'_>, t: f64, with_slope: bool| -> anyhow::Result<()> {
            if let Drive::FromWorkspace(table) = &spec.drive {
                let now: Vec<f64> = (0..3).map(|i| table.theta_at(i, t)).collect();
                inst.set_real(&cmd_vrs, &now)?;
                if with_slope {
                    let next: Vec<f64> = (0..3).map(|i| table.theta_at(i, t + spec.step)).collect();
                    let slope: Vec<f64> = (0..3).map(|i| (next[i] - now[i]) / spec.step).collect();
                    inst.set_real_input_derivatives(&cmd_vrs, &[1, 1, 1], &slope)?;
                }
                if let Some(vr) = magnet_vr {
                    inst.set_boolean(&[vr], &[table.magnet_at(t)])?;
                }
            }
            Ok(())
        };
    inst.enter_initialization()?;
    apply(&mut inst, 0.0, false)?;
    inst.exit_initialization()
        .with_context(|| format!("initializing {}", spec.name))?;

    let mut names = vec!["time".to_string()];
    names.extend(outputs.iter().map(|v| v.name.clone()));
    let mut rows = Vec::new();
    let mut record = |inst: &mut crate::master::Instance<'_>, t: f64| -> anyhow::Result<()> {
        let mut row = Vec::with_capacity(outputs.len() + 1);
        row.push(t);
        for v in &outputs {
            row.push(inst.get_variable(v)?.as_f64());
        }
        rows.push(row);
        Ok(())
    };
    record(&mut inst, 0.0)?;
    let n = (spec.stop / spec.step).round() as usize;
    let report_every = (n / 20).max(1);
    for k in 0..n {
        let t = k as f64 * spec.step;
        apply(&mut inst, t, true)?;
        match inst
            .do_step(t, spec.step, true)
            .with_context(|| format!("{}: step at t = {t} s", spec.name))?
        {
            StepStatus::Ok | StepStatus::Warning => {}
            other => bail!(
                "{}: fmi2DoStep at t = {t} s returned {other:?}; FMU log: {:?}",
                spec.name,
                inst.take_log()
            ),
        }
        record(&mut inst, (k + 1) as f64 * spec.step)?;
        if (k + 1) % report_every == 0 {
            progress((k + 1) as f64 / n as f64);
        }
    }
    inst.terminate()?;
    Ok(SimulationResult {
        names,
        rows,
        terminated_at: None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn from_workspace_interpolation_and_hold() {
        let t = JointTable {
            time: vec![0.0, 1.0, 3.0],
            theta: vec![[0.0, 1.0, 2.0], [1.0, 1.0, 0.0], [3.0, 0.0, 0.0]],
            magnet: vec![false, true, false],
        };
        assert_eq!(t.theta_at(0, -1.0), 0.0);
        assert_eq!(t.theta_at(0, 0.5), 0.5);
        assert_eq!(t.theta_at(0, 2.0), 2.0);
        assert_eq!(t.theta_at(2, 0.25), 1.5);
        assert_eq!(t.theta_at(0, 9.0), 3.0);
        assert!(!t.magnet_at(0.99));
        assert!(t.magnet_at(1.0));
        assert!(!t.magnet_at(3.5));
        assert!(t.to_csv().starts_with("time,theta_cmd[1]"));
    }
}
