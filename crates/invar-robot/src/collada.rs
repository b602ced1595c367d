//! COLLADA (`.dae`) meshes, as published URDFs use for visuals: the triangles of every
//! `<instance_geometry>` in the visual scene, placed by its nodes' transforms (`matrix`,
//! `translate`, `rotate`, `scale`), in metres (`<unit meter>`) and Z up (`<up_axis>`), with the
//! diffuse colour of the bound material. `<triangles>` and `<polylist>` (fan-triangulated) are
//! read; other primitives are skipped. Bounded like the other readers.

use crate::mesh::MAX_MESH_VERTICES;
use nalgebra::{Matrix4, Point3, Rotation3, Unit, Vector3};
use quick_xml::events::Event;
use std::collections::HashMap;

/// One coloured part of a mesh: vertices (world-placed, metres) and triangles.
#[derive(Debug, Clone, PartialEq)]
pub struct MeshPart {
    /// Vertex positions.
    pub positions: Vec<Point3<f64>>,
    /// Triangles as indices into `positions`.
    pub triangles: Vec<[u32; 3]>,
    /// RGBA diffuse colour, if the material gives one.
    pub color: Option<[f64; 4]>,
}

/// A parsed XML element: what the reader below needs of it.
#[derive(Debug, Default)]
struct Element {
    name: String,
    attributes: HashMap<String, String>,
    text: String,
    children: Vec<Element>,
}

impl Element {
    fn child(&self, name: &str) -> Option<&Element> {
        self.children.iter().find(|c| c.name == name)
    }
    fn children<'a>(&'a self, name: &'a str) -> impl Iterator<Item = &'a Element> {
        self.children.iter().filter(move |c| c.name == name)
    }
    fn attr(&self, name: &str) -> Option<&str> {
        self.attributes.get(name).map(String::as_str)
    }
    /// Every element below (and including) this one, depth first.
    fn walk<'a>(&'a self, out: &mut Vec<&'a Element>) {
        out.push(self);
        for c in &self.children {
            c.walk(out);
        }
    }
    fn numbers(&self) -> Result<Vec<f64>, ColladaError> {
        self.text
            .split_whitespace()
            .map(|w| {
                w.parse::<f64>()
                    .map_err(|_| ColladaError(format!("<{}>: `{w}` is not a number", self.name)))
            })
            .collect()
    }
}

/// The document's root element (namespaces dropped from names).
fn parse(text: &str) -> Result<Element, ColladaError> {
    let mut reader = quick_xml::Reader::from_str(text);
    let mut stack: Vec<Element> = vec![Element::default()];
    let open = |e: &quick_xml::events::BytesStart| -> Result<Element, ColladaError> {
        let name = String::from_utf8_lossy(e.local_name().as_ref()).into_owned();
        let mut attributes = HashMap::new();
        for a in e.attributes() {
            let a = a.map_err(|err| format!("bad attribute: {err}"))?;
            let value = a.unescape_value().map_err(|err| format!("bad attribute: {err}"))?;
            attributes.insert(
                String::from_utf8_lossy(a.key.local_name().as_ref()).into_owned(),
                value.into_owned(),
            );
        }
        Ok(Element {
            name,
            attributes,
            ..Element::default()
        })
    };
    loop {
        match reader.read_event().map_err(|e| format!("not XML: {e}"))? {
            Event::Start(e) => stack.push(open(&e)?),
            Event::Empty(e) => {
                let el = open(&e)?;
                stack.last_mut().expect("root").children.push(el);
            }
            Event::End(_) => {
                let el = stack.pop().expect("balanced");
                stack.last_mut().ok_or("unbalanced XML")?.children.push(el);
            }
            Event::Text(t) => {
                let t = t.decode().map_err(|e| format!("bad text: {e}"))?;
                stack.last_mut().expect("root").text.push_str(&t);
            }
            Event::Eof => break,
            _ => {}
        }
    }
    let root = stack.pop().ok_or("empty document")?;
    root.children
        .into_iter()
        .find(|c| c.name == "COLLADA")
        .ok_or_else(|| "no <COLLADA> element".into())
}

/// A node's own transform: its `matrix`, `translate`, `rotate` and `scale` children in order.
fn node_transform(node: &Element) -> Result<Matrix4<f64>, ColladaError> {
    let mut m = Matrix4::identity();
    for c in &node.children {
        let v = match c.name.as_str() {
            "matrix" | "translate" | "rotate" | "scale" => c.numbers()?,
            _ => continue,
        };
        let t = match (c.name.as_str(), v.len()) {
            ("matrix", 16) => Matrix4::from_row_slice(&v),
            ("translate", 3) => Matrix4::new_translation(&Vector3::new(v[0], v[1], v[2])),
            ("rotate", 4) => {
                Rotation3::from_axis_angle(&Unit::new_normalize(Vector3::new(v[0], v[1], v[2])), v[3].to_radians())
                    .to_homogeneous()
            }
            ("scale", 3) => Matrix4::new_nonuniform_scaling(&Vector3::new(v[0], v[1], v[2])),
            (name, n) => return Err(format!("<{name}> with {n} numbers").into()),
        };
        m *= t;
    }
    Ok(m)
}

/// The id a `#id` URL points at.
fn target(url: &str) -> &str {
    url.trim_start_matches('#')
}

/// Reads the COLLADA document `text`.
pub fn collada_parts(text: &str) -> Result<Vec<MeshPart>, ColladaError> {
    collada_parts_of(text)
}

/// A COLLADA document that cannot be read: what is wrong in it.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct ColladaError(pub String);

impl From<String> for ColladaError {
    fn from(message: String) -> ColladaError {
        ColladaError(message)
    }
}

impl From<&str> for ColladaError {
    fn from(message: &str) -> ColladaError {
        ColladaError(message.to_string())
    }
}

fn collada_parts_of(text: &str) -> Result<Vec<MeshPart>, ColladaError> {
    let root = parse(text)?;
    let mut all = Vec::new();
    root.walk(&mut all);
    let by_id: HashMap<&str, &Element> = all.iter().filter_map(|e| e.attr("id").map(|id| (id, *e))).collect();
    let base = base_transform(&root)?;
    // The visual scene the document instantiates (else the first one).
    let scene = root
        .child("scene")
        .and_then(|s| s.child("instance_visual_scene"))
        .and_then(|i| i.attr("url"))
        .and_then(|u| by_id.get(target(u)).copied())
        .or_else(|| {
            root.child("library_visual_scenes")
                .and_then(|l| l.child("visual_scene"))
        })
        .ok_or("no visual scene")?;
    let mut parts = Vec::new();
    let mut vertices = 0usize;
    let mut stack: Vec<(&Element, Matrix4<f64>)> = scene.children("node").map(|n| (n, base)).collect();
    while let Some((node, parent)) = stack.pop() {
        let m = parent * node_transform(node)?;
        for child in node.children("node") {
            stack.push((child, m));
        }
        for inst in node.children("instance_geometry") {
            let geometry = inst
                .attr("url")
                .and_then(|u| by_id.get(target(u)))
                .ok_or("an instance_geometry without its geometry")?;
            let Some(mesh) = geometry.child("mesh") else { continue };
            let colors = material_colors(inst, &by_id);
            for prim in mesh
                .children
                .iter()
                .filter(|c| c.name == "triangles" || c.name == "polylist")
            {
                let mut part = primitive(prim, &m, &by_id, &mut vertices)?;
                part.color = prim.attr("material").and_then(|s| colors.get(s)).copied();
                parts.push(part);
            }
        }
    }
    Ok(parts)
}

/// The document's unit and up axis as a transform to metres, z up.
fn base_transform(root: &Element) -> Result<Matrix4<f64>, ColladaError> {
    let asset = root.child("asset");
    let meter = asset
        .and_then(|a| a.child("unit"))
        .and_then(|u| u.attr("meter"))
        .map_or(Ok(1.0), |m| {
            m.parse::<f64>().map_err(|_| format!("<unit meter=\"{m}\">"))
        })?;
    let up = asset.and_then(|a| a.child("up_axis")).map_or("Z_UP", |u| u.text.trim());
    let mut base = Matrix4::new_scaling(meter);
    match up {
        "Z_UP" => {}
        // Y up: rotate +y onto +z.
        "Y_UP" => {
            base = Rotation3::from_axis_angle(&Vector3::x_axis(), std::f64::consts::FRAC_PI_2).to_homogeneous() * base
        }
        "X_UP" => {
            base = Rotation3::from_axis_angle(&Vector3::y_axis(), -std::f64::consts::FRAC_PI_2).to_homogeneous() * base
        }
        other => return Err(format!("<up_axis>{other}</up_axis>").into()),
    }
    Ok(base)
}

/// The diffuse colour of each material symbol an `<instance_geometry>` binds.
fn material_colors<'a>(inst: &'a Element, by_id: &HashMap<&str, &'a Element>) -> HashMap<&'a str, [f64; 4]> {
    let mut colors: HashMap<&str, [f64; 4]> = HashMap::new();
    let bound = inst.child("bind_material").and_then(|b| b.child("technique_common"));
    for im in bound.iter().flat_map(|t| t.children("instance_material")) {
        let color = im
            .attr("target")
            .and_then(|t| by_id.get(target(t)))
            .and_then(|mat| mat.child("instance_effect"))
            .and_then(|ie| ie.attr("url"))
            .and_then(|u| by_id.get(target(u)))
            .and_then(|effect| {
                let mut inner = Vec::new();
                effect.walk(&mut inner);
                inner
                    .into_iter()
                    .find(|e| e.name == "diffuse")
                    .and_then(|d| d.child("color"))
            })
            .and_then(|c| c.numbers().ok())
            .filter(|v| v.len() == 4);
        if let (Some(symbol), Some(c)) = (im.attr("symbol"), color) {
            colors.insert(symbol, [c[0], c[1], c[2], c[3]]);
        }
    }
    colors
}

/// One `<triangles>` or `<polylist>` under the transform `m`: its positions and triangles (no
/// colour: the caller binds it);
/// `vertices` counts every position read so far (bounded by [`MAX_MESH_VERTICES`]).
fn primitive(
    prim: &Element,
    m: &Matrix4<f64>,
    by_id: &HashMap<&str, &Element>,
    vertices: &mut usize,
) -> Result<MeshPart, ColladaError> {
    let inputs: Vec<&Element> = prim.children("input").collect();
    let stride = inputs
        .iter()
        .filter_map(|i| i.attr("offset")?.parse::<usize>().ok())
        .max()
        .unwrap_or(0)
        + 1;
    let vertex_input = inputs
        .iter()
        .find(|i| i.attr("semantic") == Some("VERTEX"))
        .ok_or("a primitive without VERTEX")?;
    let offset: usize = vertex_input
        .attr("offset")
        .unwrap_or("0")
        .parse()
        .map_err(|_| "a bad input offset")?;
    // VERTEX → <vertices> → its POSITION source's float_array.
    let verts = vertex_input
        .attr("source")
        .and_then(|s| by_id.get(target(s)))
        .ok_or("VERTEX names no <vertices>")?;
    let position = verts
        .children("input")
        .find(|i| i.attr("semantic") == Some("POSITION"))
        .and_then(|i| i.attr("source"))
        .and_then(|s| by_id.get(target(s)))
        .and_then(|src| src.child("float_array"))
        .ok_or("no POSITION source")?
        .numbers()?;
    if position.len() % 3 != 0 {
        return Err("a POSITION array whose length is not a multiple of 3".into());
    }
    let count = position.len() / 3;
    *vertices += count;
    if *vertices > MAX_MESH_VERTICES {
        return Err(format!("more than {MAX_MESH_VERTICES} vertices").into());
    }
    let positions: Vec<Point3<f64>> = position
        .chunks_exact(3)
        .map(|c| {
            Point3::from_homogeneous(m * nalgebra::Vector4::new(c[0], c[1], c[2], 1.0)).unwrap_or(Point3::origin())
        })
        .collect();
    let p = prim.child("p").map_or(Ok(Vec::new()), |p| p.numbers())?;
    let index = |k: usize| -> Result<u32, ColladaError> {
        let v = *p.get(k * stride + offset).ok_or("a <p> shorter than its count")?;
        if v < 0.0 || v as usize >= count {
            return Err(format!("vertex index {v} of {count}").into());
        }
        Ok(v as u32)
    };
    let mut triangles = Vec::new();
    if prim.name == "triangles" {
        for t in 0..p.len() / (3 * stride) {
            triangles.push([index(3 * t)?, index(3 * t + 1)?, index(3 * t + 2)?]);
        }
    } else {
        let counts = prim.child("vcount").map_or(Ok(Vec::new()), |v| v.numbers())?;
        let mut k = 0;
        for c in counts {
            let c = c as usize;
            for i in 1..c.saturating_sub(1) {
                triangles.push([index(k)?, index(k + i)?, index(k + i + 1)?]);
            }
            k += c;
        }
    }
    Ok(MeshPart {
        positions,
        triangles,
        color: None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const TRIANGLE: &str = r##"<?xml version="1.0"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
  <asset><unit meter="0.001"/><up_axis>Y_UP</up_axis></asset>
  <library_effects><effect id="red-effect"><profile_COMMON><technique sid="common"><phong>
    <diffuse><color>1 0 0 1</color></diffuse></phong></technique></profile_COMMON></effect></library_effects>
  <library_materials><material id="red"><instance_effect url="#red-effect"/></material></library_materials>
  <library_geometries><geometry id="g"><mesh>
    <source id="g-pos"><float_array id="g-pos-a" count="12">0 0 0 1000 0 0 0 1000 0 0 0 1000</float_array></source>
    <vertices id="g-v"><input semantic="POSITION" source="#g-pos"/></vertices>
    <triangles material="m" count="1"><input semantic="VERTEX" source="#g-v" offset="0"/><input semantic="NORMAL" source="#n" offset="1"/>
      <p>0 0 1 0 2 0</p></triangles>
    <polylist count="1"><input semantic="VERTEX" source="#g-v" offset="0"/><vcount>4</vcount><p>0 1 2 3</p></polylist>
  </mesh></geometry></library_geometries>
  <library_visual_scenes><visual_scene id="s">
    <node id="outer"><translate>0 500 0</translate>
      <node id="inner"><instance_geometry url="#g"><bind_material><technique_common>
        <instance_material symbol="m" target="#red"/></technique_common></bind_material></instance_geometry></node>
    </node>
  </visual_scene></library_visual_scenes>
  <scene><instance_visual_scene url="#s"/></scene>
</COLLADA>"##;

    #[test]
    fn units_up_axis_nodes_strides_polylists_and_colours() {
        let parts = collada_parts(TRIANGLE).unwrap();
        assert_eq!(parts.len(), 2);
        let t = &parts[0];
        assert_eq!(t.triangles, vec![[0, 1, 2]]);
        assert_eq!(t.color, Some([1.0, 0.0, 0.0, 1.0]));
        // mm → m; translated 0.5 along the file's y (up), which is the world's z.
        let close = |p: &Point3<f64>, e: [f64; 3]| (p - Point3::from(e)).norm() < 1e-12;
        assert!(close(&t.positions[0], [0.0, 0.0, 0.5]), "{:?}", t.positions[0]);
        assert!(close(&t.positions[1], [1.0, 0.0, 0.5]));
        assert!(close(&t.positions[2], [0.0, 0.0, 1.5]));
        assert!(close(&t.positions[3], [0.0, -1.0, 0.5]));
        // A quad: two triangles of a fan; no material, no colour.
        assert_eq!(parts[1].triangles, vec![[0, 1, 2], [0, 2, 3]]);
        assert_eq!(parts[1].color, None);
    }

    #[test]
    fn bad_documents_are_refused_with_a_reason() {
        assert!(collada_parts("<nope/>").unwrap_err().0.contains("COLLADA"));
        let bad_index = TRIANGLE.replace("<p>0 0 1 0 2 0</p>", "<p>0 0 1 0 9 0</p>");
        assert!(collada_parts(&bad_index).unwrap_err().0.contains("vertex index 9"));
        let bad_number = TRIANGLE.replace("1000 0 0 0 1000", "1000 0 x 0 1000");
        assert!(
            collada_parts(&bad_number)
                .unwrap_err()
                .0
                .contains("`x` is not a number")
        );
    }
}
