//! modelDescription.xml generation: the committed copy is current, the XML
//! parses back into the same structure, `<ModelStructure>` follows the
//! table, and the GUID depends on the interface and on nothing else.

use std::sync::OnceLock;

use deltafmu::cosim::*;
use deltafmu::dev_model::DevModel;
use deltafmu::model_description::{self, schema::FmiModelDescription};

/// Every FMU's committed model descriptions (modelDescription/, FMI 2.0 and, for the Delta
/// FMUs, FMI 3.0) are the ones its variable table generates now.
#[test]
fn committed_model_descriptions_are_current() {
    let mut fmi3 = 0;
    for kind in deltafmu::fmus::FmuKind::ALL {
        for version in kind.versions() {
            let path = kind.committed_model_description_for(version).unwrap();
            let committed = std::fs::read_to_string(&path).unwrap_or_default();
            assert!(
                committed == kind.model_description_for(version),
                "{} is stale or missing: refresh it with `cargo run -- build-fmu --write-model-description`",
                path.display()
            );
            if version == deltafmu::fmus::FmiVersion::V3 {
                assert!(committed.contains(r#"fmiVersion="3.0""#));
                fmi3 += 1;
            }
        }
    }
    assert_eq!(
        fmi3, 3,
        "DeltaRobot, DeltaPlant and DeltaPlanner have FMI 3.0 FMUs"
    );
}

#[test]
fn tables_are_valid() {
    assert_eq!(
        model_description::check_table::<DevModel>(),
        Vec::<String>::new()
    );
    assert_eq!(
        model_description::check_table::<deltafmu::DeltaRobot>(),
        Vec::<String>::new()
    );
    assert_eq!(
        model_description::check_table::<deltafmu::DeltaPlant>(),
        Vec::<String>::new()
    );
    assert_eq!(
        model_description::check_table::<deltafmu::DeltaPlanner>(),
        Vec::<String>::new()
    );
}

/// The packaged date comes from the sources, never the clock: `SOURCE_DATE_EPOCH` first (the
/// reproducible-builds convention), else the last commit; a bad value is refused by name.
#[test]
fn generation_time_is_reproducible() {
    use deltafmu::fmus::generation_time_from;
    assert_eq!(
        generation_time_from(Some("1765776000")).unwrap().as_deref(),
        Some("2025-12-15T05:20:00Z")
    );
    let e = generation_time_from(Some("yesterday"))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("SOURCE_DATE_EPOCH") && e.contains("yesterday"),
        "{e}"
    );
    let from_git = generation_time_from(None).unwrap();
    if let Some(t) = from_git {
        assert!(t.ends_with('Z') && t.len() == 20, "{t}");
    }
}

#[test]
fn xml_parses_back_to_the_same_description() {
    let xml = model_description::generate::<DevModel>();
    assert!(xml.starts_with("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<fmiModelDescription"));
    let parsed: FmiModelDescription = serde_xml_rs::from_str(&xml).expect("parses");
    assert_eq!(parsed, model_description::description::<DevModel>());
}

#[test]
fn model_structure_lists_outputs_with_their_dependencies() {
    let d = model_description::description::<DevModel>();
    let vars = &d.model_variables.variables;
    let index = |name: &str| vars.iter().position(|v| v.name == name).unwrap() + 1;
    let outputs = d.model_structure.outputs.unwrap().unknowns;
    let out_idx: Vec<usize> = outputs.iter().map(|u| u.index).collect();
    let expected: Vec<usize> = vars
        .iter()
        .enumerate()
        .filter(|(_, v)| v.causality == "output")
        .map(|(i, _)| i + 1)
        .collect();
    assert_eq!(out_idx, expected);
    let a = outputs.iter().find(|u| u.index == index("a")).unwrap();
    assert_eq!(
        a.dependencies.as_deref(),
        Some(index("u").to_string().as_str())
    );
    let x = outputs.iter().find(|u| u.index == index("x")).unwrap();
    assert_eq!(x.dependencies.as_deref(), Some(""));
    // InitialUnknowns: outputs (initial calculated) and the calculated parameter.
    let init: Vec<usize> = d
        .model_structure
        .initial_unknowns
        .unwrap()
        .unknowns
        .iter()
        .map(|u| u.index)
        .collect();
    let mut want = expected.clone();
    want.push(index("time_constant"));
    want.sort_unstable();
    assert_eq!(init, want);
    assert!(!d.co_simulation.provides_directional_derivative);
    assert!(d.co_simulation.can_interpolate_inputs);
    assert_eq!(d.co_simulation.max_output_derivative_order, 1);
}

#[test]
fn html_documentation_lists_every_variable() {
    let html = model_description::html::documentation::<DevModel>();
    for v in DevModel::variables() {
        assert!(
            html.contains(&format!("<code>{}</code>", v.name)),
            "{}",
            v.name
        );
    }
    assert!(html.contains("|v| &gt; 1e-9 m/s"));
    assert!(html.contains(&model_description::guid::<DevModel>()));
}

/// DevModel with its table passed through `edit` (variant `N`).
#[derive(Clone)]
struct Variant<const N: u8>(DevModel);

fn edited(n: u8) -> Vec<Variable> {
    let mut t = DevModel::variables().to_vec();
    match n {
        0 => {}
        1 => t[0].description = "A different description",
        2 => t[0].ty = VarType::Real(Some(2.0)),
        3 => t[0].vr = 42,
        4 => t[0].max = Some(5.0),
        5 => t[1].name = "stiffness",
        6 => t[2].variability = Variability::Fixed,
        7 => t.pop().map(|_| ()).unwrap(),
        _ => unreachable!(),
    }
    t
}

macro_rules! variant_table {
    ($($n:literal),*) => {
        fn table(n: u8) -> &'static [Variable] {
            $(
                if n == $n {
                    static T: OnceLock<Vec<Variable>> = OnceLock::new();
                    return T.get_or_init(|| edited($n));
                }
            )*
            unreachable!()
        }
    };
}
variant_table!(0, 1, 2, 3, 4, 5, 6, 7);

impl<const N: u8> CoSimModel for Variant<N> {
    fn info() -> &'static ModelInfo {
        DevModel::info()
    }
    fn variables() -> &'static [Variable] {
        table(N)
    }
    fn units() -> &'static [UnitDef] {
        DevModel::units()
    }
    fn new(ctx: &InstanceContext) -> Self {
        Variant(DevModel::new(ctx))
    }
    fn do_step(&mut self, t: f64, h: f64, l: &mut dyn Logger) -> Result<StepOutcome, ModelError> {
        self.0.do_step(t, h, l)
    }
    forward_to_dev_model!(Variant);
}

#[test]
fn guid_changes_with_the_interface_and_only_then() {
    use model_description::guid;
    let g = guid::<DevModel>();
    assert_eq!(g.len(), 38);
    assert!(g.starts_with('{') && g.ends_with('}'));
    assert_eq!(g, guid::<DevModel>(), "deterministic");
    // Same interface: unchanged table, other description, other start value.
    assert_eq!(guid::<Variant<0>>(), g);
    assert_eq!(guid::<Variant<1>>(), g);
    assert_eq!(guid::<Variant<2>>(), g);
    // Interface changes: value reference, bounds, name, variability, a variable less.
    let changed = [
        guid::<Variant<3>>(),
        guid::<Variant<4>>(),
        guid::<Variant<5>>(),
        guid::<Variant<6>>(),
        guid::<Variant<7>>(),
    ];
    for (i, c) in changed.iter().enumerate() {
        assert_ne!(*c, g, "variant {}", i + 3);
        for d in &changed[i + 1..] {
            assert_ne!(c, d);
        }
    }
    // The XML carries the GUID the layer checks.
    let d = model_description::description::<Variant<3>>();
    assert_eq!(d.guid, guid::<Variant<3>>());
}
