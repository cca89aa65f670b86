//! The FMU's enumerated Integer parameters `mode`, `drive` and `profile`:
//! each choice's number, short name and label are written once, here. The
//! variable table takes their bounds and descriptions from these enums, the
//! configuration parses them with [`TryFrom<i32>`], and masters (the gate
//! experiment) set them with [`Choice::number`].

use crate::dynamics::DriveMode;
use crate::planner::ProfileKind;

/// An enumerated Integer parameter of the FMU.
pub trait Choice: Copy + Eq + Sized + 'static {
    /// The FMU variable that holds the choice.
    const VARIABLE: &'static str;
    /// Every choice, in number order.
    const ALL: &'static [Self];

    /// The Integer value of the choice.
    fn number(self) -> i32;
    /// A short name (error messages).
    fn name(self) -> &'static str;
    /// What the choice does (variable description).
    fn label(self) -> &'static str;

    /// The choice with Integer value `n`.
    fn from_number(n: i32) -> Option<Self> {
        Self::ALL.iter().copied().find(|c| c.number() == n)
    }

    /// `VARIABLE = number`, e.g. `drive = 2`: the condition under which a
    /// variable takes effect, for descriptions.
    fn condition(self) -> String {
        format!("{} = {}", Self::VARIABLE, self.number())
    }

    /// `1 = label, 2 = label, ...` (the variable's description).
    fn listing() -> String {
        Self::ALL
            .iter()
            .map(|c| format!("{} = {}", c.number(), c.label()))
            .collect::<Vec<_>>()
            .join(", ")
    }

    /// `1 (name), 2 (name) or 3 (name)` (the rule a bad value breaks).
    fn alternatives() -> String {
        let all: Vec<String> = Self::ALL
            .iter()
            .map(|c| format!("{} ({})", c.number(), c.name()))
            .collect();
        match all.split_last() {
            Some((last, rest)) if !rest.is_empty() => format!("{} or {last}", rest.join(", ")),
            _ => all.concat(),
        }
    }

    /// The smallest and largest numbers (the variable's bounds).
    fn bounds() -> (f64, f64) {
        let numbers = Self::ALL.iter().map(|c| c.number());
        (
            f64::from(numbers.clone().min().unwrap_or(0)),
            f64::from(numbers.max().unwrap_or(0)),
        )
    }
}

/// A value of an enumerated Integer parameter that names no choice.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{variable} = {value}: must be {alternatives}")]
pub struct UnknownChoice {
    /// The FMU variable.
    pub variable: &'static str,
    /// The refused value.
    pub value: i32,
    /// The accepted values, e.g. `1 (sine), 2 (trapezoid), ...`.
    pub alternatives: String,
}

macro_rules! choice {
    (
        $(#[$meta:meta])*
        $ty:ident, $variable:literal {
            $( $(#[$vmeta:meta])* $variant:ident = $n:literal, $name:expr, $label:expr; )+
        }
    ) => {
        $(#[$meta])*
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
        pub enum $ty {
            $( $(#[$vmeta])* $variant = $n, )+
        }

        impl Choice for $ty {
            const VARIABLE: &'static str = $variable;
            const ALL: &'static [Self] = &[$($ty::$variant),+];
            fn number(self) -> i32 {
                self as i32
            }
            fn name(self) -> &'static str {
                match self { $($ty::$variant => $name),+ }
            }
            fn label(self) -> &'static str {
                match self { $($ty::$variant => $label),+ }
            }
        }

        impl TryFrom<i32> for $ty {
            type Error = UnknownChoice;
            fn try_from(value: i32) -> Result<Self, UnknownChoice> {
                <$ty as Choice>::from_number(value).ok_or_else(|| UnknownChoice {
                    variable: $variable,
                    value,
                    alternatives: <$ty as Choice>::alternatives(),
                })
            }
        }

        impl From<$ty> for i32 {
            fn from(c: $ty) -> i32 {
                c.number()
            }
        }
    };
}

choice! {
    /// `mode`: what the joints follow.
    Mode, "mode" {
        /// Run the internal program (String `program`).
        Program = 1, "program", "run the internal program";
        /// Follow the Real inputs `theta_cmd[1..3]`.
        External = 2, "external", "follow the theta_cmd inputs";
    }
}

choice! {
    /// `drive`: how the joints are driven.
    Drive, "drive" {
        /// Prescribed motion (Adams motion drive).
        Prescribed = 1, "prescribed", "prescribed motion (Adams motion drive)";
        /// Servo motor ([`crate::dynamics::ServoParams`]).
        Servo = 2, "servo", "servo motor";
    }
}

choice! {
    /// `profile`: the planner's joint profile ([`ProfileKind`], whose names
    /// label the choices).
    Profile, "profile" {
        /// [`ProfileKind::Sine`].
        Sine = 1, ProfileKind::Sine.name(), ProfileKind::Sine.name();
        /// [`ProfileKind::Trapezoid`].
        Trapezoid = 2, ProfileKind::Trapezoid.name(), ProfileKind::Trapezoid.name();
        /// [`ProfileKind::Quintic`].
        Quintic = 3, ProfileKind::Quintic.name(), ProfileKind::Quintic.name();
        /// [`ProfileKind::AdamsStep`].
        AdamsStep = 4, ProfileKind::AdamsStep.name(), ProfileKind::AdamsStep.name();
    }
}

choice! {
    /// `input_interpolation`: how joint setpoints that come without derivatives become motion
    /// within a step (`mode = 2`; [`super::setpoints`]).
    InputInterpolation, "input_interpolation" {
        /// A C1 Catmull-Rom cubic through the setpoints, two communication steps late.
        Cubic = 1, "cubic", "C1 cubic through the setpoints, two communication steps late";
        /// Linear between the setpoints, one communication step late.
        Linear = 2, "linear", "linear between the setpoints, one communication step late";
        /// Each setpoint held over its step (the joints jump).
        Hold = 3, "hold", "each setpoint held over its step (the joints jump; the nonlinear model runs)";
    }
}

impl Drive {
    /// The choice a library drive mode corresponds to.
    pub fn of(mode: &DriveMode) -> Drive {
        match mode {
            DriveMode::Prescribed => Drive::Prescribed,
            DriveMode::Servo(_) => Drive::Servo,
        }
    }
}

impl From<Profile> for ProfileKind {
    fn from(p: Profile) -> ProfileKind {
        match p {
            Profile::Sine => ProfileKind::Sine,
            Profile::Trapezoid => ProfileKind::Trapezoid,
            Profile::Quintic => ProfileKind::Quintic,
            Profile::AdamsStep => ProfileKind::AdamsStep,
        }
    }
}

impl From<ProfileKind> for Profile {
    fn from(k: ProfileKind) -> Profile {
        match k {
            ProfileKind::Sine => Profile::Sine,
            ProfileKind::Trapezoid => Profile::Trapezoid,
            ProfileKind::Quintic => Profile::Quintic,
            ProfileKind::AdamsStep => Profile::AdamsStep,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_round_trip_and_texts_read_as_before() {
        for &p in Profile::ALL {
            assert_eq!(Profile::try_from(p.number()), Ok(p));
            assert_eq!(Profile::from(ProfileKind::from(p)), p);
            assert_eq!(p.label(), ProfileKind::from(p).name());
        }
        assert_eq!(
            Profile::listing(),
            "1 = sine, 2 = trapezoid, 3 = quintic, 4 = adams-step"
        );
        assert_eq!(
            Profile::alternatives(),
            "1 (sine), 2 (trapezoid), 3 (quintic) or 4 (adams-step)"
        );
        assert_eq!(Drive::Servo.condition(), "drive = 2");
        assert_eq!(Mode::bounds(), (1.0, 2.0));
        assert!(Mode::try_from(3).is_err());
    }
}
