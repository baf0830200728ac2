//! `gyroflex ssp` and its SystemStructure.ssd writer (src/package/ssp):
//! the SSP 1.0 structure of the closed loop of `models/bus_4vscmg_servo.toml`
//! with a controller FMU (here a stand-in archive holding only a
//! modelDescription.xml: the writer reads nothing else), the connections
//! matched by name or read from a file, and the errors naming the variable
//! and the FMU. The XSD validation and the simulation of the package are in
//! tests/python/test_ssp.py (fmpy carries the SSP 1.0 schemas).

use gyroflex::model::Model;
use gyroflex::package::archive::zip_bytes;
use gyroflex::package::ssp::ssd::{FMU_TYPE, SSD_NAMESPACE, SSV_NAMESPACE};
use gyroflex::package::ssp::{layout, plant_fmu, resolve, Connect, LoopFmus};
use gyroflex::package::{Entry, PackageOptions};
use quick_xml::events::Event;
use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::Command;

const INPUTS: [&str; 7] = [
    "bus.quat[1]",
    "bus.quat[2]",
    "bus.quat[3]",
    "bus.quat[4]",
    "bus.omega[1]",
    "bus.omega[2]",
    "bus.omega[3]",
];
const OUTPUTS: [&str; 2] = ["cmg1.gamma_dot_cmd", "cmg1.Omega_cmd"];

fn model_path() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("models/bus_4vscmg_servo.toml")
}

/// A controller FMU's archive: a modelDescription.xml with the given
/// inputs, outputs and one parameter (`omega_n`, never connected).
fn controller_fmu(inputs: &[&str], outputs: &[&str]) -> Vec<u8> {
    let var = |name: &str, causality: &str| {
        format!(
            "<ScalarVariable name=\"{name}\" valueReference=\"0\" causality=\"{causality}\"><Real start=\"0\"/></ScalarVariable>"
        )
    };
    let mut vars: Vec<String> = inputs.iter().map(|n| var(n, "input")).collect();
    vars.extend(outputs.iter().map(|n| var(n, "output")));
    vars.push(var("omega_n", "parameter"));
    let xml = format!(
        "<?xml version=\"1.0\"?><fmiModelDescription fmiVersion=\"2.0\" modelName=\"c\" guid=\"g\">\
         <CoSimulation modelIdentifier=\"c\"/><ModelVariables>{}</ModelVariables></fmiModelDescription>",
        vars.concat()
    );
    zip_bytes(&[Entry {
        path: "modelDescription.xml".into(),
        bytes: xml.into_bytes(),
    }])
    .unwrap()
}

/// The plant FMU of the servo bus, bundling a stand-in library (the .ssd
/// writer reads only its modelDescription.xml).
fn plant() -> (Model, Vec<u8>) {
    let model = Model::from_file(&model_path()).unwrap();
    let lib = tempfile::NamedTempFile::new().unwrap();
    std::fs::write(lib.path(), b"not a library").unwrap();
    let opts = PackageOptions {
        library: Some(lib.path().to_path_buf()),
    };
    let (bytes, _) = plant_fmu(&model, &opts).unwrap();
    (model, bytes)
}

fn fmus<'a>(plant: &'a [u8], controller: &'a [u8]) -> LoopFmus<'a> {
    LoopFmus {
        plant,
        plant_label: "bus_4vscmg_servo from models/bus_4vscmg_servo.toml".into(),
        controller,
        controller_label: "steering_law.fmu".into(),
    }
}

/// An element: its path of tags from the root and its attributes.
type Element = (Vec<String>, Vec<(String, String)>);

/// Every element of an XML text.
fn elements(xml: &str) -> Vec<Element> {
    let mut r = quick_xml::Reader::from_str(xml);
    let (mut path, mut out) = (Vec::<String>::new(), Vec::new());
    loop {
        match r.read_event().unwrap() {
            Event::Start(e) => {
                path.push(String::from_utf8(e.name().as_ref().to_vec()).unwrap());
                out.push((path.clone(), attrs(&e)));
            }
            Event::Empty(e) => {
                let mut p = path.clone();
                p.push(String::from_utf8(e.name().as_ref().to_vec()).unwrap());
                out.push((p, attrs(&e)));
            }
            Event::End(_) => {
                path.pop();
            }
            Event::Eof => break,
            _ => {}
        }
    }
    out
}

fn attrs(e: &quick_xml::events::BytesStart) -> Vec<(String, String)> {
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

fn attr<'a>(a: &'a [(String, String)], key: &str) -> &'a str {
    a.iter()
        .find(|(k, _)| k == key)
        .map(|(_, v)| v.as_str())
        .unwrap_or_else(|| panic!("no attribute {key} in {a:?}"))
}

fn ends_with(path: &[String], tail: &[&str]) -> bool {
    path.len() >= tail.len()
        && path[path.len() - tail.len()..]
            .iter()
            .zip(tail)
            .all(|(a, b)| a == b)
}

fn ssd_of(entries: &[Entry]) -> String {
    let e = entries
        .iter()
        .find(|e| e.path == "SystemStructure.ssd")
        .unwrap();
    String::from_utf8(e.bytes.clone()).unwrap()
}

#[test]
fn the_ssd_has_the_ssp_1_0_structure_of_the_closed_loop() {
    let (model, plant) = plant();
    let controller = controller_fmu(&INPUTS, &OUTPUTS);
    let entries = layout(
        &model,
        &fmus(&plant, &controller),
        &Connect::Auto,
        &[],
        60.0,
    )
    .unwrap();
    let paths: Vec<&str> = entries.iter().map(|e| e.path.as_str()).collect();
    assert_eq!(
        paths,
        [
            "SystemStructure.ssd",
            "resources/plant.fmu",
            "resources/controller.fmu"
        ]
    );
    assert_eq!(entries[1].bytes, plant);
    assert_eq!(entries[2].bytes, controller);

    let all = elements(&ssd_of(&entries));
    let (root_path, root) = &all[0];
    assert_eq!(root_path, &["ssd:SystemStructureDescription"]);
    assert_eq!(attr(root, "xmlns:ssd"), SSD_NAMESPACE);
    assert_eq!(
        attr(root, "xmlns:ssc"),
        "http://ssp-standard.org/SSP1/SystemStructureCommon"
    );
    assert_eq!(attr(root, "version"), "1.0");
    assert_eq!(attr(root, "name"), "bus_4vscmg_servo_closed_loop");

    let components: Vec<_> = all
        .iter()
        .filter(|(p, _)| ends_with(p, &["ssd:System", "ssd:Elements", "ssd:Component"]))
        .map(|(_, a)| (attr(a, "name"), attr(a, "type"), attr(a, "source")))
        .collect();
    assert_eq!(
        components,
        [
            ("plant", FMU_TYPE, "resources/plant.fmu"),
            ("controller", FMU_TYPE, "resources/controller.fmu")
        ]
    );

    // Connectors: the connected variables only (not the controller's
    // parameter, nor the plant's other ~490 variables), kinds from the
    // causalities, each typed ssc:Real.
    let connectors = |component: &str, kind: &str| -> Vec<String> {
        let mut names = Vec::new();
        let mut inside = false;
        for (p, a) in &all {
            if ends_with(p, &["ssd:Elements", "ssd:Component"]) {
                inside = attr(a, "name") == component;
            } else if inside
                && ends_with(p, &["ssd:Connectors", "ssd:Connector"])
                && attr(a, "kind") == kind
            {
                names.push(attr(a, "name").to_string());
            }
        }
        names
    };
    assert_eq!(connectors("plant", "output"), INPUTS);
    assert_eq!(connectors("plant", "input"), OUTPUTS);
    assert_eq!(connectors("controller", "input"), INPUTS);
    assert_eq!(connectors("controller", "output"), OUTPUTS);
    assert!(connectors("controller", "parameter").is_empty());
    let typed = all
        .iter()
        .filter(|(p, _)| ends_with(p, &["ssd:Connector", "ssc:Real"]))
        .count();
    assert_eq!(typed, 2 * (INPUTS.len() + OUTPUTS.len()));

    let connections: Vec<_> = all
        .iter()
        .filter(|(p, _)| ends_with(p, &["ssd:System", "ssd:Connections", "ssd:Connection"]))
        .map(|(_, a)| {
            (
                attr(a, "startElement").to_string(),
                attr(a, "startConnector").to_string(),
                attr(a, "endElement").to_string(),
                attr(a, "endConnector").to_string(),
            )
        })
        .collect();
    let mut expected: Vec<_> = INPUTS
        .iter()
        .map(|n| {
            (
                "plant".to_string(),
                n.to_string(),
                "controller".to_string(),
                n.to_string(),
            )
        })
        .collect();
    expected.extend(OUTPUTS.iter().map(|n| {
        (
            "controller".to_string(),
            n.to_string(),
            "plant".to_string(),
            n.to_string(),
        )
    }));
    assert_eq!(connections, expected);

    let experiment: Vec<_> = all
        .iter()
        .filter(|(p, _)| p == &["ssd:SystemStructureDescription", "ssd:DefaultExperiment"])
        .collect();
    assert_eq!(experiment.len(), 1);
    assert_eq!(attr(&experiment[0].1, "startTime"), "0");
    assert_eq!(attr(&experiment[0].1, "stopTime"), "60");
}

#[test]
fn a_connections_file_gives_the_connections_it_lists() {
    let (_, plant) = plant();
    let controller = controller_fmu(&INPUTS, &OUTPUTS);
    let text = "# the attitude only\nplant.bus.quat[1] -> controller.bus.quat[1]\n\n\
                controller.cmg1.Omega_cmd -> plant.cmg1.Omega_cmd  # wheel\n";
    let connect = Connect::File {
        text: text.into(),
        file: "loop.txt".into(),
    };
    let (_, found) = resolve(&fmus(&plant, &controller), &connect).unwrap();
    let pairs: Vec<_> = found
        .iter()
        .map(|c| {
            format!(
                "{}.{}>{}.{}",
                c.start_element, c.start_connector, c.end_element, c.end_connector
            )
        })
        .collect();
    assert_eq!(
        pairs,
        [
            "plant.bus.quat[1]>controller.bus.quat[1]",
            "controller.cmg1.Omega_cmd>plant.cmg1.Omega_cmd"
        ]
    );
}

fn file_error(text: &str) -> String {
    let (_, plant) = plant();
    let controller = controller_fmu(&INPUTS, &OUTPUTS);
    let connect = Connect::File {
        text: text.into(),
        file: "loop.txt".into(),
    };
    resolve(&fmus(&plant, &controller), &connect).unwrap_err()
}

#[test]
fn an_unknown_variable_in_a_connections_file_is_named_with_its_fmu_and_line() {
    let e = file_error("plant.bus.quat[1] -> controller.bus.quat[1]\nplant.bus.quatt[2] -> controller.bus.quat[2]\n");
    assert_eq!(
        e,
        "loop.txt:2: the plant FMU (bus_4vscmg_servo from models/bus_4vscmg_servo.toml) has no variable \"bus.quatt[2]\""
    );
    let e = file_error("plant.bus.quat[1] -> controller.bus.q[1]\n");
    assert_eq!(
        e,
        "loop.txt:1: the controller FMU (steering_law.fmu) has no variable \"bus.q[1]\""
    );
    let e = file_error("plant.bus.quat[1] -> ctrl.bus.quat[1]\n");
    assert!(
        e.contains("unknown element \"ctrl\" (the elements are plant, controller)"),
        "{e}"
    );
}

#[test]
fn a_connection_against_the_causalities_or_feeding_an_input_twice_is_refused() {
    let e = file_error("controller.bus.quat[1] -> plant.cmg1.Omega_cmd\n");
    assert_eq!(
        e,
        "loop.txt:1: \"bus.quat[1]\" of the controller FMU (steering_law.fmu) is input, not an output"
    );
    let e = file_error("plant.bus.quat[1] -> controller.bus.quat[1]\nplant.bus.quat[2] -> controller.bus.quat[1]\n");
    assert!(
        e.contains("the input controller.bus.quat[1] is connected twice"),
        "{e}"
    );
    let e = file_error("plant.bus.quat[1] controller.bus.quat[1]\n");
    assert!(
        e.starts_with("loop.txt:1: expected `element.variable -> element.variable`"),
        "{e}"
    );
}

#[test]
fn auto_names_a_controller_variable_the_plant_lacks() {
    let (_, plant) = plant();
    let controller = controller_fmu(&["bus.quat[1]", "bus.attitude[1]"], &OUTPUTS);
    let e = resolve(&fmus(&plant, &controller), &Connect::Auto).unwrap_err();
    assert_eq!(
        e,
        "the controller FMU (steering_law.fmu) reads the input \"bus.attitude[1]\", but the plant FMU \
         (bus_4vscmg_servo from models/bus_4vscmg_servo.toml) has no output of that name"
    );
    let controller = controller_fmu(&INPUTS, &["cmg1.gamma_dot"]);
    let e = resolve(&fmus(&plant, &controller), &Connect::Auto).unwrap_err();
    assert!(
        e.contains("writes the output \"cmg1.gamma_dot\", but the plant FMU")
            && e.ends_with("has no input of that name"),
        "{e}"
    );
}

fn gyroflex() -> Command {
    Command::new(env!("CARGO_BIN_EXE_gyroflex"))
}

#[test]
fn the_command_writes_the_ssp_and_reports_a_bad_connection() {
    let dir = tempfile::tempdir().unwrap();
    let controller = dir.path().join("steering_law.fmu");
    std::fs::write(&controller, controller_fmu(&INPUTS, &OUTPUTS)).unwrap();
    let lib = dir.path().join("libstand_in.so");
    std::fs::write(&lib, b"not a library").unwrap();
    let out = dir.path().join("out/slew.ssp"); // the folder is made
    let run = |extra: &[&str]| {
        gyroflex()
            .arg("ssp")
            .arg(model_path())
            .arg("--controller")
            .arg(&controller)
            .arg("--library")
            .arg(&lib)
            .args(extra)
            .output()
            .unwrap()
    };
    let ok = run(&["-o", out.to_str().unwrap(), "--stop-time", "40"]);
    assert!(
        ok.status.success(),
        "{}",
        String::from_utf8_lossy(&ok.stderr)
    );
    let mut zip = zip::ZipArchive::new(std::fs::File::open(&out).unwrap()).unwrap();
    let mut ssd = String::new();
    zip.by_name("SystemStructure.ssd")
        .unwrap()
        .read_to_string(&mut ssd)
        .unwrap();
    assert!(
        ssd.contains("<ssd:DefaultExperiment startTime=\"0\" stopTime=\"40\"/>"),
        "{ssd}"
    );
    assert_eq!(zip.len(), 3);

    let bad = dir.path().join("bad.txt");
    std::fs::write(&bad, "plant.bus.omegaa[1] -> controller.bus.omega[1]\n").unwrap();
    let failed = run(&[
        "-o",
        out.to_str().unwrap(),
        "--connect",
        bad.to_str().unwrap(),
    ]);
    assert!(!failed.status.success());
    let stderr = String::from_utf8_lossy(&failed.stderr);
    assert!(
        stderr.contains(&format!(
            "{}:1: the plant FMU (bus_4vscmg_servo from ",
            bad.display()
        )) && stderr.contains("has no variable \"bus.omegaa[1]\""),
        "{stderr}"
    );
    let wrong = run(&["-o", dir.path().join("slew.zip").to_str().unwrap()]);
    assert!(String::from_utf8_lossy(&wrong.stderr).contains("expected a file name ending in .ssp"));
}

#[test]
fn parameter_values_are_carried_as_each_components_inline_parameter_set() {
    let (model, plant) = plant();
    let controller = controller_fmu(&INPUTS, &OUTPUTS);
    let given = [
        "plant.cmg1.gamma0=1.6207963267948966".to_string(),
        "plant.bus.inertia[1]=90".to_string(),
        "controller.omega_n=0.3".to_string(),
    ];
    let entries = layout(
        &model,
        &fmus(&plant, &controller),
        &Connect::Auto,
        &given,
        60.0,
    )
    .unwrap();
    let all = elements(&ssd_of(&entries));
    assert_eq!(attr(&all[0].1, "xmlns:ssv"), SSV_NAMESPACE);
    // (component, parameter set name, parameter, value), in order.
    let mut found = Vec::new();
    let mut component = String::new();
    let mut set = String::new();
    let mut parameter = String::new();
    for (p, a) in &all {
        if ends_with(p, &["ssd:Elements", "ssd:Component"]) {
            component = attr(a, "name").to_string();
        } else if ends_with(
            p,
            &[
                "ssd:Component",
                "ssd:ParameterBindings",
                "ssd:ParameterBinding",
                "ssd:ParameterValues",
                "ssv:ParameterSet",
            ],
        ) {
            assert_eq!(attr(a, "version"), "1.0");
            set = attr(a, "name").to_string();
        } else if ends_with(p, &["ssv:ParameterSet", "ssv:Parameters", "ssv:Parameter"]) {
            parameter = attr(a, "name").to_string();
        } else if ends_with(p, &["ssv:Parameter", "ssv:Real"]) {
            let value: f64 = attr(a, "value").parse().unwrap();
            found.push((component.clone(), set.clone(), parameter.clone(), value));
        }
    }
    let s = |x: &str| x.to_string();
    assert_eq!(
        found,
        [
            (s("plant"), s("plant"), s("cmg1.gamma0"), 1.6207963267948966),
            (s("plant"), s("plant"), s("bus.inertia[1]"), 90.0),
            (s("controller"), s("controller"), s("omega_n"), 0.3),
        ]
    );
}

#[test]
fn a_bad_parameter_value_names_the_variable_and_the_fmu() {
    let (model, plant) = plant();
    let controller = controller_fmu(&INPUTS, &OUTPUTS);
    let err = |arg: &str| {
        layout(
            &model,
            &fmus(&plant, &controller),
            &Connect::Auto,
            &[arg.to_string()],
            60.0,
        )
        .unwrap_err()
    };
    assert_eq!(
        err("plant.cmg1.gamma00=1"),
        "--parameter plant.cmg1.gamma00=1: the plant FMU (bus_4vscmg_servo from models/bus_4vscmg_servo.toml) \
         has no variable \"cmg1.gamma00\""
    );
    assert_eq!(
        err("controller.bus.quat[1]=1"),
        "--parameter controller.bus.quat[1]=1: \"bus.quat[1]\" of the controller FMU (steering_law.fmu) is input (Real), \
         not a Real parameter"
    );
    assert!(err("plant.cmg1.gamma0=fast").ends_with("\"fast\" is not a number"));
    assert!(err("plant.cmg1.gamma0").ends_with("expected element.variable=value"));
    let twice = [
        "controller.omega_n=0.3".to_string(),
        "controller.omega_n=0.4".to_string(),
    ];
    let e = layout(
        &model,
        &fmus(&plant, &controller),
        &Connect::Auto,
        &twice,
        60.0,
    )
    .unwrap_err();
    assert!(e.ends_with("controller.omega_n is given twice"), "{e}");
}

#[test]
fn a_controller_that_is_not_an_fmu_is_named() {
    let (_, plant) = plant();
    let not_zip = b"PK? no".to_vec();
    let e = resolve(&fmus(&plant, &not_zip), &Connect::Auto).unwrap_err();
    assert!(
        e.starts_with("steering_law.fmu: not an FMU (zip archive)"),
        "{e}"
    );
    let no_description = zip_bytes(&[Entry {
        path: "resources/x".into(),
        bytes: vec![],
    }])
    .unwrap();
    let e = resolve(&fmus(&plant, &no_description), &Connect::Auto).unwrap_err();
    assert!(
        e.starts_with("steering_law.fmu: no modelDescription.xml"),
        "{e}"
    );
    let untyped = zip_bytes(&[Entry {
        path: "modelDescription.xml".into(),
        bytes: b"<fmiModelDescription><ModelVariables><ScalarVariable name=\"u\" causality=\"input\"/></ModelVariables></fmiModelDescription>".to_vec(),
    }])
    .unwrap();
    let e = resolve(&fmus(&plant, &untyped), &Connect::Auto).unwrap_err();
    assert_eq!(
        e,
        "steering_law.fmu: modelDescription.xml: variable \"u\" has no type element"
    );
}
