//! `gyroflex matrices`: every format written and read back with a small
//! reader of its own (JSON, NumPy .npy/.npz, MATLAB level 5), bit-exact,
//! with labels from the variable table; states given by name or as a
//! vector; one-line errors for bad state files.

use gyroflex::analysis::{export, labelled_matrices, state_from_json, LabelledMatrix};
use gyroflex::model::Model;
use gyroflex::system::State;
use gyroflex::variables::VariableTable;
use nalgebra::DMatrix;
use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::Command;

fn model_path() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("models/bus_4vscmg_flex_arrays.toml")
}

fn model() -> Model {
    Model::from_file(&model_path()).unwrap()
}

// ---- readers -------------------------------------------------------------

fn read_json(path: &Path) -> Vec<LabelledMatrix> {
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    let strings = |v: &serde_json::Value| -> Vec<String> {
        v.as_array()
            .unwrap()
            .iter()
            .map(|s| s.as_str().unwrap().to_string())
            .collect()
    };
    v["matrices"]
        .as_object()
        .unwrap()
        .iter()
        .map(|(name, m)| {
            let rows = strings(&m["rows"]);
            let cols = strings(&m["cols"]);
            let data = m["data"].as_array().unwrap();
            assert_eq!(data.len(), rows.len());
            let d = DMatrix::from_fn(rows.len(), cols.len(), |i, j| {
                data[i].as_array().unwrap()[j].as_f64().unwrap()
            });
            LabelledMatrix {
                name: name.clone(),
                rows,
                cols,
                data: d,
            }
        })
        .collect()
}

enum Npy {
    F64(Vec<usize>, Vec<f64>),
    Str(Vec<String>),
}

/// A minimal .npy v1.0 reader: `<f8` C-order arrays and `<U{w}` 1-D arrays.
fn read_npy(b: &[u8]) -> Npy {
    assert_eq!(&b[..8], b"\x93NUMPY\x01\x00", "magic and version 1.0");
    let hl = u16::from_le_bytes([b[8], b[9]]) as usize;
    assert_eq!((10 + hl) % 64, 0, "data aligned to 64 bytes");
    let h = std::str::from_utf8(&b[10..10 + hl]).unwrap();
    assert!(h.ends_with('\n'));
    assert!(h.contains("'fortran_order': False"), "{h}");
    let descr = h
        .split("'descr': '")
        .nth(1)
        .unwrap()
        .split('\'')
        .next()
        .unwrap();
    let shape_txt = h
        .split("'shape': (")
        .nth(1)
        .unwrap()
        .split(')')
        .next()
        .unwrap();
    let shape: Vec<usize> = shape_txt
        .split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(|s| s.parse().unwrap())
        .collect();
    let data = &b[10 + hl..];
    let n: usize = shape.iter().product();
    if descr == "<f8" {
        assert_eq!(data.len(), 8 * n);
        let v = data
            .chunks(8)
            .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
            .collect();
        Npy::F64(shape, v)
    } else {
        let w: usize = descr.strip_prefix("<U").unwrap().parse().unwrap();
        assert_eq!(shape.len(), 1);
        assert_eq!(data.len(), 4 * w * n);
        let v = data
            .chunks(4 * w)
            .map(|c| {
                c.chunks(4)
                    .map(|u| u32::from_le_bytes(u.try_into().unwrap()))
                    .take_while(|&u| u != 0)
                    .map(|u| char::from_u32(u).unwrap())
                    .collect()
            })
            .collect();
        Npy::Str(v)
    }
}

fn read_npz(path: &Path) -> Vec<LabelledMatrix> {
    let mut z = zip::ZipArchive::new(std::fs::File::open(path).unwrap()).unwrap();
    let mut members = std::collections::BTreeMap::new();
    for i in 0..z.len() {
        let mut f = z.by_index(i).unwrap();
        let mut b = Vec::new();
        f.read_to_end(&mut b).unwrap();
        members.insert(f.name().to_string(), read_npy(&b));
    }
    let names: Vec<String> = members
        .keys()
        .filter(|k| !k.ends_with("_rows.npy") && !k.ends_with("_cols.npy"))
        .map(|k| k.trim_end_matches(".npy").to_string())
        .collect();
    names
        .into_iter()
        .map(|name| {
            let strs = |k: String| match &members[&k] {
                Npy::Str(s) => s.clone(),
                _ => panic!("{k} is not a string array"),
            };
            let (shape, v) = match &members[&format!("{name}.npy")] {
                Npy::F64(s, v) => (s.clone(), v.clone()),
                _ => panic!("{name} is not <f8"),
            };
            assert_eq!(shape.len(), 2);
            LabelledMatrix {
                rows: strs(format!("{name}_rows.npy")),
                cols: strs(format!("{name}_cols.npy")),
                data: DMatrix::from_row_slice(shape[0], shape[1], &v),
                name,
            }
        })
        .collect()
}

enum MatVar {
    Double(DMatrix<f64>),
    Char(Vec<String>),
}

/// A minimal reader of uncompressed little-endian level 5 MAT-files with
/// double and char matrices.
fn read_mat(path: &Path) -> Vec<(String, MatVar)> {
    let b = std::fs::read(path).unwrap();
    assert!(b[..116].starts_with(b"MATLAB 5.0 MAT-file"));
    assert_eq!(&b[124..128], &[0x00, 0x01, b'I', b'M']);
    let u32at = |p: usize| u32::from_le_bytes(b[p..p + 4].try_into().unwrap()) as usize;
    let pad8 = |n: usize| n.div_ceil(8) * 8;
    let mut out = Vec::new();
    let mut p = 128;
    while p < b.len() {
        assert_eq!(u32at(p), 14, "miMATRIX");
        let end = p + 8 + u32at(p + 4);
        let mut q = p + 8;
        let mut sub = Vec::new();
        while q < end {
            let (ty, n) = (u32at(q), u32at(q + 4));
            sub.push((ty, b[q + 8..q + 8 + n].to_vec()));
            q += 8 + pad8(n);
        }
        assert_eq!(q, end);
        assert_eq!(sub.len(), 4);
        assert_eq!(sub[0].0, 6, "array flags miUINT32");
        let class = sub[0].1[0];
        assert_eq!(sub[1].0, 5, "dimensions miINT32");
        let dims: Vec<usize> = sub[1]
            .1
            .chunks(4)
            .map(|c| i32::from_le_bytes(c.try_into().unwrap()) as usize)
            .collect();
        assert_eq!(sub[2].0, 1, "name miINT8");
        let name = String::from_utf8(sub[2].1.clone()).unwrap();
        let (r, c) = (dims[0], dims[1]);
        let var = match class {
            6 => {
                assert_eq!(sub[3].0, 9, "miDOUBLE");
                let v: Vec<f64> = sub[3]
                    .1
                    .chunks(8)
                    .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
                    .collect();
                MatVar::Double(DMatrix::from_column_slice(r, c, &v))
            }
            4 => {
                assert_eq!(sub[3].0, 4, "miUINT16");
                let v: Vec<u16> = sub[3]
                    .1
                    .chunks(2)
                    .map(|c| u16::from_le_bytes(c.try_into().unwrap()))
                    .collect();
                MatVar::Char(
                    (0..r)
                        .map(|i| {
                            let s: String = (0..c)
                                .map(|j| char::from_u32(v[j * r + i] as u32).unwrap())
                                .collect();
                            s.trim_end().to_string()
                        })
                        .collect(),
                )
            }
            k => panic!("class {k}"),
        };
        out.push((name, var));
        p = end;
    }
    out
}

fn read_mat_matrices(path: &Path) -> Vec<LabelledMatrix> {
    let vars = read_mat(path);
    let get = |n: &str| vars.iter().find(|v| v.0 == n).map(|v| &v.1);
    match get("model") {
        Some(MatVar::Char(s)) => assert_eq!(s, &["bus_4vscmg_flex_arrays".to_string()]),
        _ => panic!("no model name"),
    }
    vars.iter()
        .filter_map(|(name, v)| match v {
            MatVar::Double(d) => {
                let labels = |suffix: &str| match get(&format!("{name}_{suffix}")) {
                    Some(MatVar::Char(s)) => s.clone(),
                    _ => panic!("no labels {name}_{suffix}"),
                };
                Some(LabelledMatrix {
                    name: name.clone(),
                    rows: labels("rows"),
                    cols: labels("cols"),
                    data: d.clone(),
                })
            }
            _ => None,
        })
        .collect()
}

// ---- tests ---------------------------------------------------------------

fn assert_same(written: &[LabelledMatrix], read: &[LabelledMatrix], what: &str) {
    assert_eq!(written.len(), read.len(), "{what}: number of matrices");
    for w in written {
        let r = read
            .iter()
            .find(|r| r.name == w.name)
            .unwrap_or_else(|| panic!("{what}: no {}", w.name));
        assert_eq!(w.rows, r.rows, "{what}: {} rows", w.name);
        assert_eq!(w.cols, r.cols, "{what}: {} cols", w.name);
        assert_eq!(w.data.shape(), r.data.shape(), "{what}: {} shape", w.name);
        // Bit-exact: every format stores the IEEE doubles (JSON as the
        // shortest round-trip decimal).
        for (a, b) in w.data.iter().zip(r.data.iter()) {
            assert_eq!(
                a.to_bits(),
                b.to_bits(),
                "{what}: {} entry {a} read as {b}",
                w.name
            );
        }
    }
}

/// Each format read back by its own reader equals what was written, bit
/// for bit, labels included; and the labels are the variable table's
/// names of the speeds (in `u` order: the diagonal of `M` carries the
/// modal mass 1 at the `eta_dot` labels) and of the devices.
#[test]
fn every_format_reads_back_exactly_with_labels() {
    let m = model();
    let mats = labelled_matrices(&m, &State::initial(&m).x).unwrap();
    let names: Vec<&str> = mats.iter().map(|l| l.name.as_str()).collect();
    assert_eq!(
        names,
        ["M", "G", "D", "K", "B_1", "B_2", "B_3", "Q_nl", "Q_ext", "delta"]
    );
    let table = VariableTable::new(&m);
    let mm = &mats[0];
    assert_eq!(mm.rows.len(), m.nu);
    for (i, r) in mm.rows.iter().enumerate() {
        assert!(table.find(r).is_some(), "{r} is not a variable");
        if r.contains(".eta_dot[") {
            // Bus-fixed arrays: rigid-part modal mass of a mass-normalised
            // beam mode is 1 (FE exact to ~1e-12) plus nothing else.
            assert!(
                (mm.data[(i, i)] - 1.0).abs() < 1e-5,
                "{r}: {}",
                mm.data[(i, i)]
            );
        }
    }
    assert_eq!(mats[4].cols[0], "cmg1.gamma_dot");
    assert_eq!(mats[5].cols[1], "cmg2.gamma_ddot");
    assert_eq!(mats[6].cols[3], "cmg4.Omega_dot");
    let dir = tempfile::tempdir().unwrap();
    for (ext, reader) in [
        ("json", read_json as fn(&Path) -> Vec<LabelledMatrix>),
        ("npz", read_npz),
        ("mat", read_mat_matrices),
    ] {
        let p = dir.path().join(format!("m.{ext}"));
        export::write_file(&p, &m.name, 0.0, &mats).unwrap();
        assert_same(&mats, &reader(&p), ext);
    }
    let bad = dir.path().join("m.txt");
    let e = export::write_file(&bad, &m.name, 0.0, &mats).unwrap_err();
    assert!(e.contains("unknown format"), "{e}");
}

/// The command line writes the same file as the library; a state by name
/// changes what it should (G is linear in the wheel speed: doubling
/// cmg1.Omega while the others are zero doubles G exactly, as 2·x is exact
/// in floating point); a vector state of the wrong length, an unknown name
/// and a non-number are one-line errors naming the file.
#[test]
fn command_line_states_and_errors() {
    let m = model();
    let dir = tempfile::tempdir().unwrap();
    let exe = env!("CARGO_BIN_EXE_gyroflex");
    let run = |state: &Path, out: &Path| {
        Command::new(exe)
            .arg("matrices")
            .arg(model_path())
            .arg("--state")
            .arg(state)
            .arg("-o")
            .arg(out)
            .output()
            .unwrap()
    };
    let g_at = |omega: f64| {
        let s = dir.path().join(format!("s{omega}.json"));
        std::fs::write(
            &s,
            format!(
                r#"{{"cmg1.Omega": {omega}, "cmg2.Omega": 0, "cmg3.Omega": 0, "cmg4.Omega": 0, "time": 2.5}}"#
            ),
        )
        .unwrap();
        let out = dir.path().join(format!("g{omega}.npz"));
        let r = run(&s, &out);
        assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
        read_npz(&out)
            .into_iter()
            .find(|l| l.name == "G")
            .unwrap()
            .data
    };
    let (g1, g2) = (g_at(300.0), g_at(600.0));
    assert!(g1.amax() > 0.0);
    assert_eq!(g2, &g1 * 2.0);
    // Whole-vector form: the initial state reproduces the default output.
    let x = State::initial(&m).x;
    let s = dir.path().join("x.json");
    std::fs::write(&s, serde_json::json!({ "t": 0.0, "x": x }).to_string()).unwrap();
    let out = dir.path().join("x.json.json");
    assert!(run(&s, &out).status.success());
    let lib = labelled_matrices(&m, &x).unwrap();
    assert_same(&lib, &read_json(&out), "cli json");
    for (text, msg) in [
        (
            r#"{"x": [1.0, 2.0]}"#,
            "\"x\" has 2 entries, the model's state has",
        ),
        (
            r#"{"bus.joint.q[9]": 1.0}"#,
            "\"bus.joint.q[9]\" is not a state variable",
        ),
        (
            r#"{"cmg1.Omega": "fast"}"#,
            "\"cmg1.Omega\" must be a number",
        ),
        ("[1, 2]", "expected a JSON object"),
    ] {
        let p = dir.path().join("bad.json");
        std::fs::write(&p, text).unwrap();
        let r = run(&p, &dir.path().join("never.json"));
        assert!(!r.status.success());
        let err = String::from_utf8_lossy(&r.stderr).to_string();
        assert_eq!(err.lines().count(), 1, "{err}");
        assert!(
            err.starts_with(&format!("error: {}: ", p.display())) && err.contains(msg),
            "{err}"
        );
        // The library gives the same message.
        let e = state_from_json(&m, text, "f").unwrap_err();
        assert!(e.starts_with("f: ") && e.contains(msg), "{e}");
    }
}
