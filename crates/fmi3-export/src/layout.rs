//! The FMI 3.0 view of an [`fmu_model`] variable table: one declaration per variable, grouped.
//!
//! - A run `base[1]`, `base[2]`, ..., `base[n]` of table rows (n >= 2) with consecutive value
//!   references, the same type, causality, variability, initial, unit, display unit and bounds
//!   becomes one FMI 3.0 array variable `base` with `<Dimension start="n"/>`; every other row
//!   stays a scalar under its structured name (`tool.x`).
//! - The FMI 3.0 value reference of a variable is its first row's value reference + 1:
//!   value reference 0 is `time` (the independent variable `fmi-export` 0.3 reserves), and the
//!   table's references are unique across types, so the FMI 3.0 ones are too.

use std::any::TypeId;
use std::collections::BTreeMap;
use std::sync::{PoisonError, RwLock};

use fmu_model::{BaseType, CoSimModel, Variable};

/// One FMI 3.0 variable: a scalar (one row) or an array (its rows, element 1 first).
#[derive(Clone, Debug, PartialEq)]
pub struct Var3 {
    /// The FMI 3.0 name (`theta_cmd` for an array, the row's name for a scalar).
    pub name: String,
    /// The FMI 3.0 value reference (first row's value reference + 1).
    pub vr: u32,
    /// The table rows, in element order.
    pub rows: Vec<&'static Variable>,
    /// Whether it is declared as an array (with `<Dimension>`).
    pub array: bool,
}

impl Var3 {
    /// The first row (its attributes are the variable's).
    pub fn head(&self) -> &'static Variable {
        self.rows[0]
    }
    /// The base type.
    pub fn base_type(&self) -> BaseType {
        self.head().ty.base_type()
    }
}

/// The FMI 3.0 variables of a table, in table order.
#[derive(Debug)]
pub struct Layout {
    /// Every variable.
    pub vars: Vec<Var3>,
    by_vr: BTreeMap<u32, usize>,
}

impl Layout {
    /// Group `table` (see the module docs).
    pub fn new(table: &'static [Variable]) -> Layout {
        let mut vars: Vec<Var3> = Vec::new();
        let mut used = vec![false; table.len()];
        for (i, v) in table.iter().enumerate() {
            if used[i] {
                continue;
            }
            used[i] = true;
            let mut rows = vec![v];
            if let Some(base) = element(v.name, 1) {
                for k in 2.. {
                    let want = format!("{base}[{k}]");
                    let next = table.iter().enumerate().find(|(j, w)| {
                        !used[*j]
                            && w.name == want
                            && u64::from(w.vr) == u64::from(v.vr) + (k as u64 - 1)
                            && same_kind(v, w)
                    });
                    match next {
                        Some((j, w)) => {
                            used[j] = true;
                            rows.push(w);
                        }
                        None => break,
                    }
                }
            }
            let array = rows.len() >= 2;
            let name = if array {
                element(v.name, 1).unwrap_or(v.name).to_string()
            } else {
                v.name.to_string()
            };
            vars.push(Var3 {
                name,
                vr: v.vr + 1,
                rows,
                array,
            });
        }
        // A lone `x[1]` keeps its structured name: no array of one.
        let by_vr = vars.iter().enumerate().map(|(i, v)| (v.vr, i)).collect();
        Layout { vars, by_vr }
    }

    /// The variable with FMI 3.0 value reference `vr`.
    pub fn by_vr(&self, vr: u32) -> Option<&Var3> {
        self.by_vr.get(&vr).map(|&i| &self.vars[i])
    }

    /// The variable named `name` (FMI 3.0 name).
    pub fn by_name(&self, name: &str) -> Option<&Var3> {
        self.vars.iter().find(|v| v.name == name)
    }

    /// The layout of model `M`, computed once per process (or per load of the library: kept
    /// with [`fmu_model::statics::keep`], given back at unload with [`Layout::forget_all`]).
    pub fn of<M: CoSimModel>() -> &'static Layout {
        let key = TypeId::of::<M>();
        if let Some(l) = CACHE
            .read()
            .unwrap_or_else(PoisonError::into_inner)
            .get(&key)
        {
            return l;
        }
        let mut w = CACHE.write().unwrap_or_else(PoisonError::into_inner);
        w.entry(key)
            .or_insert_with(|| fmu_model::statics::keep(Layout::new(M::variables())))
    }

    /// Empty the cache of [`Layout::of`] (its map's memory goes back to the allocator): part
    /// of the library's unload ([`crate::unload::release_at_unload`]), when no FMI call can
    /// read a layout any more.
    pub fn forget_all() {
        *CACHE.write().unwrap_or_else(PoisonError::into_inner) = BTreeMap::new();
    }
}

/// The layouts of [`Layout::of`], by model type.
static CACHE: RwLock<BTreeMap<TypeId, &'static Layout>> = RwLock::new(BTreeMap::new());

/// `base` when `name` is `base[k]`.
fn element(name: &str, k: usize) -> Option<&str> {
    name.strip_suffix(&format!("[{k}]"))
        .filter(|b| !b.is_empty() && !b.contains('['))
}

fn same_kind(a: &Variable, b: &Variable) -> bool {
    a.ty.base_type() == b.ty.base_type()
        && a.causality == b.causality
        && a.variability == b.variability
        && a.initial == b.initial
        && a.unit == b.unit
        && a.display_unit == b.display_unit
        && a.min == b.min
        && a.max == b.max
}

#[cfg(test)]
mod tests {
    use super::*;
    use fmu_model::{Causality, VarType, Variability};

    const fn row(name: &'static str, vr: u32) -> Variable {
        Variable {
            name,
            vr,
            causality: Causality::Output,
            variability: Variability::Continuous,
            initial: None,
            ty: VarType::Real(None),
            unit: Some("m"),
            display_unit: None,
            min: None,
            max: None,
            description: "",
            dependencies: None,
        }
    }

    static TABLE: [Variable; 7] = [
        row("q[1]", 0),
        row("q[2]", 1),
        row("q[3]", 2),
        row("p.x", 3),
        row("lone[1]", 4),
        row("gap[1]", 5),
        row("gap[2]", 7),
    ];

    #[test]
    fn runs_of_elements_become_arrays_and_the_rest_stay_scalars() {
        let l = Layout::new(&TABLE);
        let names: Vec<_> = l.vars.iter().map(|v| (v.name.as_str(), v.array)).collect();
        assert_eq!(
            names,
            [
                ("q", true),
                ("p.x", false),
                ("lone[1]", false),
                ("gap[1]", false),
                ("gap[2]", false)
            ]
        );
        assert_eq!(l.by_vr(1).unwrap().rows.len(), 3);
        assert_eq!(l.by_vr(4).unwrap().name, "p.x");
        assert!(
            l.by_vr(2).is_none(),
            "element 2 has no FMI 3.0 reference of its own"
        );
        assert_eq!(l.by_name("q").unwrap().vr, 1);
    }
}
