//! The packaged archive and its modelDescription.xml against the FMI 2.0
//! rules this FMU relies on.

mod common;

use common::*;
use quick_xml::events::Event;
use std::collections::{BTreeMap, BTreeSet};

#[derive(Debug, Default, Clone)]
struct Sv {
    attrs: BTreeMap<String, String>,
    ty: String,
    ty_attrs: BTreeMap<String, String>,
}

struct Desc {
    root: BTreeMap<String, String>,
    cosim: BTreeMap<String, String>,
    units: BTreeSet<String>,
    vars: Vec<Sv>,
    outputs: Vec<usize>,
    initial_unknowns: Vec<usize>,
    /// Every index listed in a `dependencies` of `Outputs`.
    output_dependencies: Vec<usize>,
    default_experiment: BTreeMap<String, String>,
    /// Enumeration types: items (name, value) by type name.
    enumerations: BTreeMap<String, Vec<(String, String)>>,
}

fn attrs(e: &quick_xml::events::BytesStart) -> BTreeMap<String, String> {
    e.attributes()
        .map(|a| {
            let a = a.unwrap();
            (
                String::from_utf8(a.key.as_ref().to_vec()).unwrap(),
                a.unescape_value().unwrap().into_owned(),
            )
        })
        .collect()
}

fn parse(xml: &str) -> Desc {
    let mut r = quick_xml::Reader::from_str(xml);
    let mut d = Desc {
        root: BTreeMap::new(),
        cosim: BTreeMap::new(),
        units: BTreeSet::new(),
        vars: Vec::new(),
        outputs: Vec::new(),
        initial_unknowns: Vec::new(),
        output_dependencies: Vec::new(),
        default_experiment: BTreeMap::new(),
        enumerations: BTreeMap::new(),
    };
    let mut simple_type = String::new();
    let mut stack: Vec<String> = Vec::new();
    loop {
        let ev = r.read_event().unwrap();
        let (e, empty) = match &ev {
            Event::Start(e) => (e.clone(), false),
            Event::Empty(e) => (e.clone(), true),
            Event::End(_) => {
                stack.pop();
                continue;
            }
            Event::Eof => break,
            _ => continue,
        };
        let name = String::from_utf8(e.name().as_ref().to_vec()).unwrap();
        let a = attrs(&e);
        let parent = stack.last().cloned().unwrap_or_default();
        match name.as_str() {
            "fmiModelDescription" => d.root = a,
            "CoSimulation" => d.cosim = a,
            "Unit" => {
                d.units.insert(a["name"].clone());
            }
            "DefaultExperiment" => d.default_experiment = a,
            "SimpleType" => {
                simple_type = a["name"].clone();
                d.enumerations.insert(simple_type.clone(), Vec::new());
            }
            "Item" if parent == "Enumeration" => {
                let items = d.enumerations.get_mut(&simple_type).unwrap();
                items.push((a["name"].clone(), a["value"].clone()));
            }
            "ScalarVariable" => d.vars.push(Sv {
                attrs: a,
                ..Default::default()
            }),
            "Real" | "String" | "Integer" | "Boolean" | "Enumeration"
                if parent == "ScalarVariable" =>
            {
                let v = d.vars.last_mut().unwrap();
                v.ty = name.clone();
                v.ty_attrs = a;
            }
            "Unknown" => {
                let i: usize = a["index"].parse().unwrap();
                assert!(!a.contains_key("dependencies") || a.contains_key("dependenciesKind"));
                if let (Some(deps), Some(k)) = (a.get("dependencies"), a.get("dependenciesKind")) {
                    // One kind per dependency.
                    assert_eq!(
                        deps.split_whitespace().count(),
                        k.split_whitespace().count()
                    );
                    if parent == "Outputs" {
                        deps.split_whitespace()
                            .for_each(|x| d.output_dependencies.push(x.parse().unwrap()));
                    }
                }
                match parent.as_str() {
                    "Outputs" => d.outputs.push(i),
                    "InitialUnknowns" => d.initial_unknowns.push(i),
                    p => panic!("Unknown under {p}"),
                }
            }
            _ => {}
        }
        if !empty {
            stack.push(name);
        }
    }
    d
}

/// FMI 2.0 structured names: `name := identifier | name '.' identifier |
/// name '[' arrayIndices ']'`, identifier `[A-Za-z_][A-Za-z0-9_]*` (or a
/// quoted name, unused here), indices unsigned integers >= 1.
fn is_structured_name(s: &str) -> bool {
    let b = s.as_bytes();
    let mut i = 0;
    let ident = |i: &mut usize| -> bool {
        if *i < b.len() && (b[*i].is_ascii_alphabetic() || b[*i] == b'_') {
            *i += 1;
            while *i < b.len() && (b[*i].is_ascii_alphanumeric() || b[*i] == b'_') {
                *i += 1;
            }
            true
        } else {
            false
        }
    };
    if !ident(&mut i) {
        return false;
    }
    while i < b.len() {
        match b[i] {
            b'.' => {
                i += 1;
                if !ident(&mut i) {
                    return false;
                }
            }
            b'[' => {
                i += 1;
                let start = i;
                while i < b.len() && b[i].is_ascii_digit() {
                    i += 1;
                }
                if i == start || b[start] == b'0' || i >= b.len() || b[i] != b']' {
                    return false;
                }
                i += 1;
            }
            _ => return false,
        }
    }
    true
}

#[test]
fn structured_name_check_rejects_bad_names() {
    for good in [
        "bus.r[1]",
        "cmg1.gamma",
        "time",
        "bus.joint.q0[7]",
        "a_b.c[12]",
    ] {
        assert!(is_structured_name(good), "{good}");
    }
    for bad in [
        "bus.r[0]",
        "1bus",
        "bus.r[]",
        "bus..r",
        "bus r",
        "bus.r[1",
        "bus.r[01]",
    ] {
        assert!(!is_structured_name(bad), "{bad}");
    }
}

/// Legal (causality, variability, initial) combinations of FMI 2.0
/// (section 2.2.7, the table of combinations), as used by this FMU.
fn legal(causality: &str, variability: &str, initial: Option<&str>) -> bool {
    matches!(
        (causality, variability, initial),
        ("parameter", "fixed" | "tunable", Some("exact"))
            | (
                "calculatedParameter",
                "fixed" | "tunable",
                Some("approx" | "calculated") | None
            )
            | ("input", "discrete" | "continuous", None)
            | ("output", "constant", Some("exact") | None)
            | (
                "output",
                "discrete" | "continuous",
                Some("exact" | "approx" | "calculated") | None
            )
            | ("local", "constant", Some("exact") | None)
            | (
                "local",
                "fixed" | "tunable",
                Some("calculated" | "approx") | None
            )
            | (
                "local",
                "discrete" | "continuous",
                Some("exact" | "approx" | "calculated") | None
            )
            | ("independent", "continuous", None)
    )
}

#[test]
fn model_description_is_complete_and_legal_for_every_model() {
    for path in models() {
        let model = gyroflex::model::Model::from_file(&path).unwrap();
        let u = package(&model);
        let xml = std::fs::read_to_string(u.root.join("modelDescription.xml")).unwrap();
        let d = parse(&xml);
        let table = gyroflex::parameters::FmuTable::new(&model);
        let p = path.display();

        assert_eq!(d.root["fmiVersion"], "2.0");
        assert_eq!(d.root["variableNamingConvention"], "structured");
        assert_eq!(d.root["guid"], u.guid());
        let id = &d.cosim["modelIdentifier"];
        assert_eq!(id, &model.name);
        for (flag, v) in [
            ("canHandleVariableCommunicationStepSize", "true"),
            ("canGetAndSetFMUstate", "true"),
            ("canSerializeFMUstate", "true"),
            ("providesDirectionalDerivative", "true"),
            ("canInterpolateInputs", "true"),
            ("maxOutputDerivativeOrder", "1"),
            ("canBeInstantiatedOnlyOncePerProcess", "false"),
        ] {
            assert_eq!(d.cosim[flag], v, "{p}: {flag}");
        }
        let de = &d.default_experiment;
        assert_eq!(
            de["startTime"].parse::<f64>().unwrap(),
            model.simulation.t_start
        );
        assert_eq!(
            de["stopTime"].parse::<f64>().unwrap(),
            model.simulation.t_end
        );
        assert_eq!(
            de["stepSize"].parse::<f64>().unwrap(),
            model.simulation.dt_out
        );
        // A tolerance only for the adaptive integrator.
        if model.solver.method.is_adaptive() {
            assert_eq!(de["tolerance"].parse::<f64>().unwrap(), model.solver.rtol);
        } else {
            assert!(!de.contains_key("tolerance"), "{p}: {de:?}");
        }

        // One ScalarVariable per table entry, value reference = index.
        assert_eq!(d.vars.len(), table.variables.len(), "{p}");
        let mut names = BTreeSet::new();
        for (i, (sv, tv)) in d.vars.iter().zip(&table.variables).enumerate() {
            let a = &sv.attrs;
            let name = &a["name"];
            assert_eq!(name, &tv.name);
            assert!(names.insert(name.clone()), "{p}: duplicate {name}");
            assert!(is_structured_name(name), "{p}: {name}");
            assert_eq!(a["valueReference"], i.to_string());
            assert!(
                !a["description"].is_empty(),
                "{p}: {name} has no description"
            );
            let (c, v, init) = (
                a["causality"].as_str(),
                a["variability"].as_str(),
                a.get("initial").map(String::as_str),
            );
            assert!(legal(c, v, init), "{p}: {name}: {c}/{v}/{init:?}");
            // start: required for inputs, parameters and constants; forbidden
            // with initial="calculated" and for the independent variable.
            let has_start = sv.ty_attrs.contains_key("start");
            let needs_start = matches!(c, "input" | "parameter") || v == "constant";
            let no_start = init == Some("calculated") || c == "independent";
            assert!(!needs_start || has_start, "{p}: {name} needs a start");
            assert!(!no_start || !has_start, "{p}: {name} must not have a start");
            if sv.ty == "Real" {
                let unit = sv.ty_attrs.get("unit").expect("every Real has a unit");
                assert!(
                    d.units.contains(unit),
                    "{p}: unit {unit} of {name} not defined"
                );
                if let Some(n) = sv.ty_attrs.get("nominal") {
                    let n: f64 = n.parse().unwrap();
                    assert!(n > 0.0 && n.is_finite(), "{p}: {name} nominal {n}");
                }
                if let Some(s) = sv.ty_attrs.get("start") {
                    let x: f64 = s.parse().unwrap();
                    assert!(x.is_finite(), "{p}: {name} start {s}");
                    if let gyroflex::parameters::FmuKind::Param(k) = tv.kind {
                        assert_eq!(x, k.get(&model.spec), "{p}: {name}");
                    }
                }
            } else if sv.ty == "Enumeration" {
                // A declared type of TypeDefinitions; the start is an item.
                let e = tv.enumeration().expect("an Enumeration parameter");
                let ty = &sv.ty_attrs["declaredType"];
                assert_eq!(ty, e.name, "{p}: {name}");
                let items = &d.enumerations[ty];
                let start = &sv.ty_attrs["start"];
                assert!(
                    items.iter().any(|(_, v)| v == start),
                    "{p}: {name} start {start}"
                );
                assert!(!sv.ty_attrs.contains_key("unit"), "{p}: {name}");
            } else {
                assert_eq!(sv.ty, "String", "{p}: {name}");
            }
        }
        // solver.method and solver.formulation are Enumerations, with the
        // model file's words as items.
        let enums: Vec<&str> = d
            .vars
            .iter()
            .filter(|v| v.ty == "Enumeration")
            .map(|v| v.attrs["name"].as_str())
            .collect();
        assert_eq!(enums, ["solver.method", "solver.formulation"], "{p}");
        let words = |ty: &str| -> Vec<String> {
            d.enumerations[ty].iter().map(|(n, _)| n.clone()).collect()
        };
        assert_eq!(words("SolverMethod"), ["rk4", "dopri5", "dop853"]);
        assert_eq!(words("SolverFormulation"), ["global", "recursive", "auto"]);
        // Some nominal values exist (so the positivity check above bites).
        assert!(d.vars.iter().any(|v| v.ty_attrs.contains_key("nominal")));

        // ModelStructure: every output in Outputs and in InitialUnknowns,
        // in order, and nothing else.
        let outputs: Vec<usize> = d
            .vars
            .iter()
            .enumerate()
            .filter(|(_, v)| v.attrs["causality"] == "output")
            .map(|(i, _)| i + 1)
            .collect();
        assert!(!outputs.is_empty());
        assert_eq!(d.outputs, outputs, "{p}");
        assert_eq!(d.initial_unknowns, outputs, "{p}");
        // Outputs depend directly only on inputs (probed by the packager;
        // tests/python/test_cosim_derivatives.py checks them numerically).
        for &i in &d.output_dependencies {
            assert_eq!(d.vars[i - 1].attrs["causality"], "input", "{p}: index {i}");
        }

        // The archive: forward-slash paths, the cdylib renamed.
        let z = zip::ZipArchive::new(std::fs::File::open(&u.fmu).unwrap()).unwrap();
        let files: BTreeSet<String> = z.file_names().map(String::from).collect();
        for f in &files {
            assert!(!f.contains('\\') && !f.starts_with('/'), "{f}");
        }
        for f in [
            "modelDescription.xml",
            "resources/model.json",
            "documentation/index.html",
            &format!("binaries/linux64/{id}.so"),
        ] {
            assert!(files.contains(f), "{p}: {f} missing from {files:?}");
        }
        assert!(!files.iter().any(|f| f.contains("libgyroflex_fmu")));
        let html = std::fs::read_to_string(u.root.join("documentation/index.html")).unwrap();
        for v in &table.variables {
            let escaped = gyroflex::package::documentation::escape(&v.name);
            assert!(
                html.contains(&format!("<code>{escaped}</code>")),
                "{p}: {}",
                v.name
            );
        }
    }
}
