//! SSP 1.0 system structures: the `SystemStructure.ssd` of an `.ssp` archive (components
//! that are FMUs, their connectors, the connections between them, parameter bindings) and
//! parameter sets (`.ssv`).
//!
//! Reading is namespace-aware ([`roxmltree`]): elements are matched by their SSP namespace,
//! whatever prefix the writing tool chose. Writing ([`SystemStructure::to_xml`],
//! [`ParameterSet::to_xml`]) gives the `ssd:`/`ssc:`/`ssv:` documents that fmpy's schema
//! validation accepts. Only what a fixed-step master needs is modelled: one flat system of
//! FMU components, connections between component connectors, and parameter bindings whose
//! values are given inline or in an `.ssv` file of the archive.

use std::fmt::Write as _;

use fmu_model::elide;

/// The SSD namespace.
pub const SSD_NS: &str = "http://ssp-standard.org/SSP1/SystemStructureDescription";
/// The SSC (common) namespace.
pub const SSC_NS: &str = "http://ssp-standard.org/SSP1/SystemStructureCommon";
/// The SSV (parameter values) namespace.
pub const SSV_NS: &str = "http://ssp-standard.org/SSP1/SystemStructureParameterValues";

/// What a malformed system structure or parameter set is.
#[derive(Debug, thiserror::Error)]
pub enum SspError {
    /// Not well-formed XML.
    #[error("{file} is not well-formed XML: {reason}")]
    Xml {
        /// The document.
        file: String,
        /// The parser's message.
        reason: String,
    },
    /// Well-formed, but not what SSP 1.0 (or this master) expects.
    #[error("{file}: {reason}")]
    Invalid {
        /// The document.
        file: String,
        /// What is wrong.
        reason: String,
    },
}

/// The direction of a connector.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ConnectorKind {
    /// Set by the master.
    Input,
    /// Read by the master.
    Output,
    /// A parameter.
    Parameter,
    /// Any other SSP kind (`calculatedParameter`, `inout`): recorded, never connected here.
    Other,
}

impl ConnectorKind {
    fn parse(text: &str) -> Self {
        match text {
            "input" => ConnectorKind::Input,
            "output" => ConnectorKind::Output,
            "parameter" => ConnectorKind::Parameter,
            _ => ConnectorKind::Other,
        }
    }

    fn name(self) -> &'static str {
        match self {
            ConnectorKind::Input => "input",
            ConnectorKind::Output => "output",
            ConnectorKind::Parameter => "parameter",
            ConnectorKind::Other => "inout",
        }
    }
}

/// The SSC type of a connector.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ConnectorType {
    /// `ssc:Real`.
    Real,
    /// `ssc:Integer`.
    Integer,
    /// `ssc:Boolean`.
    Boolean,
    /// `ssc:String`.
    String,
}

impl ConnectorType {
    fn name(self) -> &'static str {
        match self {
            ConnectorType::Real => "Real",
            ConnectorType::Integer => "Integer",
            ConnectorType::Boolean => "Boolean",
            ConnectorType::String => "String",
        }
    }
}

/// A connector of a component: one FMU variable.
#[derive(Clone, Debug, PartialEq)]
pub struct Connector {
    /// The FMU variable's name.
    pub name: String,
    /// Its direction.
    pub kind: ConnectorKind,
    /// Its type (`None` when the SSD does not say; the FMU's description does).
    pub ty: Option<ConnectorType>,
}

/// A component of the system: an FMU of the archive.
#[derive(Clone, Debug, PartialEq)]
pub struct Component {
    /// Its name (the prefix of its connectors' paths).
    pub name: String,
    /// The FMU's path inside the archive, e.g. `resources/DeltaPlant.fmu`.
    pub source: String,
    /// Its connectors.
    pub connectors: Vec<Connector>,
}

/// A connection from an output connector to an input connector.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Connection {
    /// The component the value comes from.
    pub start_element: String,
    /// Its connector.
    pub start_connector: String,
    /// The component the value goes to.
    pub end_element: String,
    /// Its connector.
    pub end_connector: String,
}

/// One parameter value, by its path `Component.variable`.
#[derive(Clone, Debug, PartialEq)]
pub struct ParameterValue {
    /// `Component.variable`.
    pub name: String,
    /// The value as text, typed by the FMU variable when applied.
    pub value: String,
    /// The SSV type element it was given as.
    pub ty: ConnectorType,
}

/// A parameter set (`ssv:ParameterSet`).
#[derive(Clone, Debug, PartialEq, Default)]
pub struct ParameterSet {
    /// Its name.
    pub name: String,
    /// The values.
    pub parameters: Vec<ParameterValue>,
}

/// Where the values of a parameter binding are.
#[derive(Clone, Debug, PartialEq)]
pub enum ParameterSource {
    /// An `.ssv` file of the archive (path relative to the archive's root).
    File(String),
    /// Inline `ssd:ParameterValues`.
    Inline(ParameterSet),
}

/// The default experiment of the system.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct SystemExperiment {
    /// Start time, s.
    pub start: Option<f64>,
    /// Stop time, s.
    pub stop: Option<f64>,
}

/// A system structure description (`SystemStructure.ssd`).
#[derive(Clone, Debug, PartialEq, Default)]
pub struct SystemStructure {
    /// The description's name.
    pub name: String,
    /// The system's name.
    pub system: String,
    /// The FMU components.
    pub components: Vec<Component>,
    /// The connections between them.
    pub connections: Vec<Connection>,
    /// The parameter bindings of the system, applied in order.
    pub parameter_bindings: Vec<ParameterSource>,
    /// The default experiment.
    pub default_experiment: SystemExperiment,
}

fn escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            c => out.push(c),
        }
    }
    out
}

fn invalid(file: &str, reason: impl Into<String>) -> SspError {
    SspError::Invalid {
        file: file.to_string(),
        reason: reason.into(),
    }
}

fn parse_doc<'a>(file: &str, text: &'a str) -> Result<roxmltree::Document<'a>, SspError> {
    roxmltree::Document::parse(text).map_err(|e| SspError::Xml {
        file: file.to_string(),
        reason: e.to_string(),
    })
}

fn is(node: &roxmltree::Node, ns: &str, name: &str) -> bool {
    node.is_element() && node.tag_name().namespace() == Some(ns) && node.tag_name().name() == name
}

fn child<'a, 'i>(
    node: roxmltree::Node<'a, 'i>,
    ns: &str,
    name: &str,
) -> Option<roxmltree::Node<'a, 'i>> {
    node.children().find(|c| is(c, ns, name))
}

fn children<'a, 'i>(
    node: roxmltree::Node<'a, 'i>,
    ns: &'static str,
    name: &'static str,
) -> impl Iterator<Item = roxmltree::Node<'a, 'i>> {
    node.children().filter(move |c| is(c, ns, name))
}

fn attr(file: &str, node: &roxmltree::Node, name: &str) -> Result<String, SspError> {
    node.attribute(name).map(str::to_string).ok_or_else(|| {
        invalid(
            file,
            format!("<{}> lacks the attribute {name}", node.tag_name().name()),
        )
    })
}

fn number(file: &str, node: &roxmltree::Node, name: &str) -> Result<Option<f64>, SspError> {
    node.attribute(name)
        .map(|t| {
            t.trim()
                .parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| {
                    invalid(
                        file,
                        format!("{name} = {:?} is not a finite number", elide(t)),
                    )
                })
        })
        .transpose()
}

fn type_of(node: &roxmltree::Node) -> Option<(ConnectorType, roxmltree::NodeId)> {
    node.children().find_map(|c| {
        let ty = match (c.tag_name().namespace(), c.tag_name().name()) {
            (Some(SSC_NS | SSV_NS), "Real") => ConnectorType::Real,
            (Some(SSC_NS | SSV_NS), "Integer") => ConnectorType::Integer,
            (Some(SSC_NS | SSV_NS), "Boolean") => ConnectorType::Boolean,
            (Some(SSC_NS | SSV_NS), "String") => ConnectorType::String,
            _ => return None,
        };
        Some((ty, c.id()))
    })
}

impl ParameterSet {
    /// Read an `ssv:ParameterSet` document.
    pub fn parse(file: &str, text: &str) -> Result<ParameterSet, SspError> {
        let doc = parse_doc(file, text)?;
        let root = doc.root_element();
        if !is(&root, SSV_NS, "ParameterSet") {
            return Err(invalid(file, "the root element is not ssv:ParameterSet"));
        }
        let mut set = parameters_of(file, root, SSV_NS)?;
        set.name = root.attribute("name").unwrap_or_default().to_string();
        Ok(set)
    }

    /// The `ssv:ParameterSet` document.
    pub fn to_xml(&self) -> String {
        let mut x = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
        let _ = writeln!(
            x,
            "<ssv:ParameterSet xmlns:ssv=\"{SSV_NS}\" version=\"1.0\" name=\"{}\">",
            escape(&self.name)
        );
        x.push_str("  <ssv:Parameters>\n");
        for p in &self.parameters {
            let _ = writeln!(
                x,
                "    <ssv:Parameter name=\"{}\">\n      <ssv:{} value=\"{}\" />\n    </ssv:Parameter>",
                escape(&p.name),
                p.ty.name(),
                escape(&p.value)
            );
        }
        x.push_str("  </ssv:Parameters>\n</ssv:ParameterSet>\n");
        x
    }
}

/// The `Parameters/Parameter` children of `node` (an `ssv:ParameterSet`).
fn parameters_of(
    file: &str,
    node: roxmltree::Node,
    ns: &'static str,
) -> Result<ParameterSet, SspError> {
    let mut set = ParameterSet::default();
    for params in children(node, ns, "Parameters") {
        for p in children(params, ns, "Parameter") {
            let name = attr(file, &p, "name")?;
            let (ty, id) = type_of(&p)
                .ok_or_else(|| invalid(file, format!("parameter {name} has no typed value")))?;
            let value_node = doc_node(&p, id);
            let value = attr(file, &value_node, "value")?;
            set.parameters.push(ParameterValue { name, value, ty });
        }
    }
    Ok(set)
}

fn doc_node<'a, 'i>(
    near: &roxmltree::Node<'a, 'i>,
    id: roxmltree::NodeId,
) -> roxmltree::Node<'a, 'i> {
    near.document()
        .get_node(id)
        .expect("an id of this document")
}

impl SystemStructure {
    /// Read a `SystemStructure.ssd` document.
    pub fn parse(file: &str, text: &str) -> Result<SystemStructure, SspError> {
        let doc = parse_doc(file, text)?;
        let root = doc.root_element();
        if !is(&root, SSD_NS, "SystemStructureDescription") {
            return Err(invalid(
                file,
                "the root element is not ssd:SystemStructureDescription",
            ));
        }
        let system =
            child(root, SSD_NS, "System").ok_or_else(|| invalid(file, "there is no ssd:System"))?;
        let mut s = SystemStructure {
            name: root.attribute("name").unwrap_or_default().to_string(),
            system: system.attribute("name").unwrap_or_default().to_string(),
            ..SystemStructure::default()
        };
        if let Some(elements) = child(system, SSD_NS, "Elements") {
            for e in elements.children().filter(|c| c.is_element()) {
                if !is(&e, SSD_NS, "Component") {
                    return Err(invalid(
                        file,
                        format!(
                            "element <{}> is not supported: this master runs one flat system of FMU components",
                            e.tag_name().name()
                        ),
                    ));
                }
                let name = attr(file, &e, "name")?;
                let ty = e
                    .attribute("type")
                    .unwrap_or("application/x-fmu-sharedlibrary");
                if ty != "application/x-fmu-sharedlibrary" {
                    return Err(invalid(
                        file,
                        format!("component {name} has type {ty:?}, not an FMU"),
                    ));
                }
                let mut connectors = Vec::new();
                if let Some(cs) = child(e, SSD_NS, "Connectors") {
                    for c in children(cs, SSD_NS, "Connector") {
                        connectors.push(Connector {
                            name: attr(file, &c, "name")?,
                            kind: ConnectorKind::parse(&attr(file, &c, "kind")?),
                            ty: type_of(&c).map(|(t, _)| t),
                        });
                    }
                }
                s.components.push(Component {
                    name,
                    source: attr(file, &e, "source")?,
                    connectors,
                });
            }
        }
        if let Some(cs) = child(system, SSD_NS, "Connections") {
            for c in children(cs, SSD_NS, "Connection") {
                let element = |a: &str| -> Result<String, SspError> {
                    let name = c.attribute(a).unwrap_or_default().to_string();
                    if name.is_empty() {
                        return Err(invalid(
                            file,
                            "a connection to or from the system's own connectors is not supported",
                        ));
                    }
                    Ok(name)
                };
                s.connections.push(Connection {
                    start_element: element("startElement")?,
                    start_connector: attr(file, &c, "startConnector")?,
                    end_element: element("endElement")?,
                    end_connector: attr(file, &c, "endConnector")?,
                });
            }
        }
        if let Some(bs) = child(system, SSD_NS, "ParameterBindings") {
            for b in children(bs, SSD_NS, "ParameterBinding") {
                if let Some(prefix) = b.attribute("prefix").filter(|p| !p.is_empty()) {
                    return Err(invalid(
                        file,
                        format!("parameter binding prefix {prefix:?} is not supported"),
                    ));
                }
                match b.attribute("source") {
                    Some(src) => s
                        .parameter_bindings
                        .push(ParameterSource::File(src.to_string())),
                    None => {
                        let values = child(b, SSD_NS, "ParameterValues").ok_or_else(|| {
                            invalid(file, "a parameter binding has neither source nor values")
                        })?;
                        let set = child(values, SSV_NS, "ParameterSet").ok_or_else(|| {
                            invalid(file, "inline parameter values hold no ssv:ParameterSet")
                        })?;
                        let mut values = parameters_of(file, set, SSV_NS)?;
                        values.name = set.attribute("name").unwrap_or_default().to_string();
                        s.parameter_bindings.push(ParameterSource::Inline(values));
                    }
                }
            }
        }
        if let Some(de) = child(root, SSD_NS, "DefaultExperiment") {
            s.default_experiment = SystemExperiment {
                start: number(file, &de, "startTime")?,
                stop: number(file, &de, "stopTime")?,
            };
        }
        for c in &s.connections {
            for (element, connector, kind) in [
                (&c.start_element, &c.start_connector, ConnectorKind::Output),
                (&c.end_element, &c.end_connector, ConnectorKind::Input),
            ] {
                let comp = s
                    .components
                    .iter()
                    .find(|k| &k.name == element)
                    .ok_or_else(|| {
                        invalid(file, format!("connection names no component {element:?}"))
                    })?;
                match comp.connectors.iter().find(|k| &k.name == connector) {
                    Some(k) if k.kind == kind => {}
                    Some(k) => {
                        return Err(invalid(
                            file,
                            format!(
                                "connector {element}.{connector} is an {} but the connection needs an {}",
                                k.kind.name(),
                                kind.name()
                            ),
                        ))
                    }
                    None => {
                        return Err(invalid(
                            file,
                            format!("component {element} has no connector {connector:?}"),
                        ))
                    }
                }
            }
        }
        Ok(s)
    }

    /// The `SystemStructure.ssd` document.
    pub fn to_xml(&self) -> String {
        let mut x = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
        let _ = writeln!(
            x,
            "<ssd:SystemStructureDescription xmlns:ssc=\"{SSC_NS}\" xmlns:ssd=\"{SSD_NS}\" xmlns:ssv=\"{SSV_NS}\" version=\"1.0\" name=\"{}\">",
            escape(&self.name)
        );
        let _ = writeln!(x, "  <ssd:System name=\"{}\">", escape(&self.system));
        if !self.parameter_bindings.is_empty() {
            x.push_str("    <ssd:ParameterBindings>\n");
            for b in &self.parameter_bindings {
                match b {
                    ParameterSource::File(src) => {
                        let _ = writeln!(
                            x,
                            "      <ssd:ParameterBinding source=\"{}\" />",
                            escape(src)
                        );
                    }
                    ParameterSource::Inline(set) => {
                        x.push_str("      <ssd:ParameterBinding>\n        <ssd:ParameterValues>\n");
                        let inner = set.to_xml();
                        // The set's document without its XML declaration and namespace
                        // declaration (declared on the root here).
                        let body = inner
                            .lines()
                            .skip(1)
                            .map(|l| l.replace(&format!(" xmlns:ssv=\"{SSV_NS}\""), ""))
                            .collect::<Vec<_>>();
                        for l in body {
                            let _ = writeln!(x, "          {l}");
                        }
                        x.push_str(
                            "        </ssd:ParameterValues>\n      </ssd:ParameterBinding>\n",
                        );
                    }
                }
            }
            x.push_str("    </ssd:ParameterBindings>\n");
        }
        x.push_str("    <ssd:Elements>\n");
        for c in &self.components {
            let _ = writeln!(
                x,
                "      <ssd:Component name=\"{}\" type=\"application/x-fmu-sharedlibrary\" source=\"{}\">",
                escape(&c.name),
                escape(&c.source)
            );
            x.push_str("        <ssd:Connectors>\n");
            for k in &c.connectors {
                match k.ty {
                    Some(ty) => {
                        let _ = writeln!(
                            x,
                            "          <ssd:Connector name=\"{}\" kind=\"{}\">\n            <ssc:{} />\n          </ssd:Connector>",
                            escape(&k.name),
                            k.kind.name(),
                            ty.name()
                        );
                    }
                    None => {
                        let _ = writeln!(
                            x,
                            "          <ssd:Connector name=\"{}\" kind=\"{}\" />",
                            escape(&k.name),
                            k.kind.name()
                        );
                    }
                }
            }
            x.push_str("        </ssd:Connectors>\n      </ssd:Component>\n");
        }
        x.push_str("    </ssd:Elements>\n");
        if !self.connections.is_empty() {
            x.push_str("    <ssd:Connections>\n");
            for c in &self.connections {
                let _ = writeln!(
                    x,
                    "      <ssd:Connection startElement=\"{}\" startConnector=\"{}\" endElement=\"{}\" endConnector=\"{}\" />",
                    escape(&c.start_element),
                    escape(&c.start_connector),
                    escape(&c.end_element),
                    escape(&c.end_connector)
                );
            }
            x.push_str("    </ssd:Connections>\n");
        }
        x.push_str("  </ssd:System>\n");
        let de = self.default_experiment;
        if de.start.is_some() || de.stop.is_some() {
            x.push_str("  <ssd:DefaultExperiment");
            if let Some(t) = de.start {
                let _ = write!(x, " startTime=\"{t:?}\"");
            }
            if let Some(t) = de.stop {
                let _ = write!(x, " stopTime=\"{t:?}\"");
            }
            x.push_str(" />\n");
        }
        x.push_str("</ssd:SystemStructureDescription>\n");
        x
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> SystemStructure {
        SystemStructure {
            name: "Gate".into(),
            system: "Gate".into(),
            components: vec![
                Component {
                    name: "A".into(),
                    source: "resources/A.fmu".into(),
                    connectors: vec![Connector {
                        name: "y[1]".into(),
                        kind: ConnectorKind::Output,
                        ty: Some(ConnectorType::Real),
                    }],
                },
                Component {
                    name: "B".into(),
                    source: "resources/B.fmu".into(),
                    connectors: vec![Connector {
                        name: "u".into(),
                        kind: ConnectorKind::Input,
                        ty: Some(ConnectorType::Real),
                    }],
                },
            ],
            connections: vec![Connection {
                start_element: "A".into(),
                start_connector: "y[1]".into(),
                end_element: "B".into(),
                end_connector: "u".into(),
            }],
            parameter_bindings: vec![
                ParameterSource::File("resources/Gate.ssv".into()),
                ParameterSource::Inline(ParameterSet {
                    name: "inline".into(),
                    parameters: vec![ParameterValue {
                        name: "B.k & <x>".into(),
                        value: "2.5".into(),
                        ty: ConnectorType::Real,
                    }],
                }),
            ],
            default_experiment: SystemExperiment {
                start: Some(0.0),
                stop: Some(4.73),
            },
        }
    }

    #[test]
    fn written_documents_read_back_the_same() {
        let s = sample();
        assert_eq!(SystemStructure::parse("x.ssd", &s.to_xml()).unwrap(), s);
        let set = ParameterSet {
            name: "P".into(),
            parameters: vec![ParameterValue {
                name: "B.flag".into(),
                value: "true".into(),
                ty: ConnectorType::Boolean,
            }],
        };
        assert_eq!(ParameterSet::parse("x.ssv", &set.to_xml()).unwrap(), set);
    }

    /// Elements are matched by namespace, not by the prefix the writer chose.
    #[test]
    fn any_prefix_reads() {
        let xml = sample()
            .to_xml()
            .replace("ssd:", "d:")
            .replace("xmlns:ssd=", "xmlns:d=");
        assert_eq!(SystemStructure::parse("x.ssd", &xml).unwrap(), sample());
    }

    #[test]
    fn broken_structures_are_refused_by_name() {
        let e = SystemStructure::parse("x.ssd", "<a")
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("x.ssd is not well-formed XML"), "{e}");
        let bad = sample()
            .to_xml()
            .replace("endConnector=\"u\"", "endConnector=\"v\"");
        let e = SystemStructure::parse("x.ssd", &bad)
            .unwrap_err()
            .to_string();
        assert_eq!(e, "x.ssd: component B has no connector \"v\"");
        let bad = sample()
            .to_xml()
            .replace(
                "startConnector=\"y[1]\" endElement=\"B\" endConnector=\"u\"",
                "startConnector=\"u\" endElement=\"A\" endConnector=\"y[1]\"",
            )
            .replace("startElement=\"A\"", "startElement=\"B\"");
        let e = SystemStructure::parse("x.ssd", &bad)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("B.u is an input but the connection needs an output"),
            "{e}"
        );
        let bad = sample()
            .to_xml()
            .replace("stopTime=\"4.73\"", "stopTime=\"soon\"");
        let e = SystemStructure::parse("x.ssd", &bad)
            .unwrap_err()
            .to_string();
        assert!(e.contains("stopTime = \"soon\""), "{e}");
    }
}
