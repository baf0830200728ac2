//! Body numbering: parents first, file order kept where the tree allows
//! (docs/model-format.md "Body numbering"; docs/derivation.md §1).

use super::super::error::{err, ModelError};
use super::super::schema::ModelFile;

/// Orders bodies so that every parent precedes its children, keeping file
/// order where the tree allows; reports unknown parents and cycles.
pub(super) fn topological_order(spec: &ModelFile) -> Result<Vec<usize>, ModelError> {
    let n = spec.bodies.len();
    let index_of = |name: &str| spec.bodies.iter().position(|b| b.name == name);
    let mut parent = vec![None; n];
    for (i, b) in spec.bodies.iter().enumerate() {
        if b.parent == "ground" {
            continue;
        }
        match index_of(&b.parent) {
            Some(p) if p == i => {
                return Err(err(
                    format!("body[{i}].parent"),
                    format!(
                        "expected another body or \"ground\", found the body itself (\"{}\")",
                        b.parent
                    ),
                ))
            }
            Some(p) => parent[i] = Some(p),
            None => {
                let known: Vec<&str> = spec.bodies.iter().map(|b| b.name.as_str()).collect();
                return Err(err(
                    format!("body[{i}].parent"),
                    format!(
                        "expected \"ground\" or one of the bodies [{}], found \"{}\"",
                        known.join(", "),
                        b.parent
                    ),
                ));
            }
        }
    }
    let mut placed = vec![false; n];
    let mut order = Vec::with_capacity(n);
    while order.len() < n {
        let before = order.len();
        for i in 0..n {
            if !placed[i] && parent[i].is_none_or(|p| placed[p]) {
                placed[i] = true;
                order.push(i);
            }
        }
        if order.len() == before {
            // Every unplaced body lies on or below a cycle: walk up from one.
            let start = (0..n).find(|i| !placed[*i]).unwrap_or(0);
            let mut seen = vec![start];
            let mut cur = start;
            while let Some(p) = parent[cur] {
                if let Some(pos) = seen.iter().position(|&s| s == p) {
                    let cyc: Vec<&str> = seen[pos..]
                        .iter()
                        .chain(std::iter::once(&p))
                        .map(|&k| spec.bodies[k].name.as_str())
                        .collect();
                    return Err(err(
                        format!("body[{}].parent", seen[pos]),
                        format!(
                            "expected a tree rooted at \"ground\", found the cycle {}",
                            cyc.join(" -> ")
                        ),
                    ));
                }
                seen.push(p);
                cur = p;
            }
            return Err(err(
                "body",
                "expected a tree rooted at \"ground\", found a cycle",
            ));
        }
    }
    Ok(order)
}
