//! The FMU's `documentation/index.html`, generated from the variable table.

use std::fmt::Write as _;

use fmu_model::{CoSimModel, VarType};

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

fn opt(x: Option<f64>) -> String {
    x.map(|v| v.to_string()).unwrap_or_default()
}

/// One self-contained HTML page: model facts, then a table of every
/// variable (name, causality, variability, type, start, unit, display unit,
/// min, max, description).
pub fn documentation<M: CoSimModel>() -> String {
    let info = M::info();
    let mut h = String::new();
    let _ = write!(
        h,
        "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>{name}</title>\n\
         <style>body{{font-family:sans-serif}}table{{border-collapse:collapse}}\
         td,th{{border:1px solid #999;padding:2px 6px}}</style></head><body>\n\
         <h1>{name}</h1>\n<p>{desc}</p>\n<p>FMI 2.0 Co-Simulation, model identifier \
         <code>{id}</code>, version {ver}, GUID <code>{guid}</code>.</p>\n\
         <p>Values are SI; the display unit is how tools may show them.</p>\n\
         <table>\n<tr><th>name</th><th>causality</th><th>variability</th><th>type</th>\
         <th>start</th><th>unit</th><th>display unit</th><th>min</th><th>max</th>\
         <th>description</th></tr>\n",
        name = esc(info.model_name),
        desc = esc(info.description),
        id = esc(info.model_identifier),
        ver = esc(info.version),
        guid = super::guid::<M>(),
    );
    for v in M::variables() {
        let (ty, start) = match v.ty {
            VarType::Real(s) => ("Real", opt(s)),
            VarType::Integer(s) => ("Integer", s.map(|x| x.to_string()).unwrap_or_default()),
            VarType::Boolean(s) => ("Boolean", s.map(|x| x.to_string()).unwrap_or_default()),
            VarType::String(s) => ("String", s.map(esc).unwrap_or_default()),
        };
        let _ = writeln!(
            h,
            "<tr><td><code>{}</code></td><td>{:?}</td><td>{:?}</td><td>{ty}</td><td>{start}</td>\
             <td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            esc(v.name),
            v.causality,
            v.variability,
            esc(v.unit.unwrap_or("")),
            esc(v.display_unit.unwrap_or("")),
            opt(v.min),
            opt(v.max),
            esc(v.description)
        );
    }
    h.push_str("</table>\n</body></html>\n");
    h
}
