//! Bad URDFs give errors that name the problem; none panics.

use invar_robot::Robot;

const LINK: &str =
    r#"<inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>"#;

fn joint(name: &str, parent: &str, child: &str) -> String {
    format!(
        r#"<joint name="{name}" type="revolute"><parent link="{parent}"/><child link="{child}"/><axis xyz="0 0 1"/>
        <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>"#
    )
}

fn robot(body: &str) -> String {
    format!(r#"<robot name="bad">{body}</robot>"#)
}

fn error_of(text: &str) -> String {
    match Robot::from_urdf_str(text, None).and_then(|r| r.serial_chain(None).map(|_| r)) {
        Ok(_) => panic!("expected an error for:\n{text}"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn missing_file() {
    let e = Robot::from_urdf_file("/nonexistent/robot.urdf")
        .unwrap_err()
        .to_string();
    assert!(e.contains("/nonexistent/robot.urdf"), "{e}");
}

#[test]
fn malformed_xml() {
    let e = error_of("<robot name=\"x\"><link name=\"a\"></robot>");
    assert!(e.contains("not valid URDF"), "{e}");
}

#[test]
fn unknown_link() {
    let e = error_of(&robot(&format!(
        r#"<link name="a">{LINK}</link>{}"#,
        joint("j", "a", "ghost")
    )));
    assert!(e.contains("ghost") && e.contains("`j`"), "{e}");
}

#[test]
fn cycle() {
    let body = format!(
        r#"<link name="a">{LINK}</link><link name="b">{LINK}</link>{}{}"#,
        joint("ab", "a", "b"),
        joint("ba", "b", "a")
    );
    let e = error_of(&robot(&body));
    assert!(e.contains("cycle"), "{e}");
}

#[test]
fn cycle_below_a_root() {
    let body = format!(
        r#"<link name="r"/><link name="a">{LINK}</link><link name="b">{LINK}</link><link name="c">{LINK}</link>{}{}{}"#,
        joint("ra", "r", "a"),
        joint("bc", "b", "c"),
        joint("cb", "c", "b")
    );
    let e = error_of(&robot(&body));
    assert!(e.contains("cycle") || e.contains("two joints"), "{e}");
}

#[test]
fn two_parents() {
    let body = format!(
        r#"<link name="a">{LINK}</link><link name="b">{LINK}</link><link name="c">{LINK}</link>{}{}"#,
        joint("ac", "a", "c"),
        joint("bc", "b", "c")
    );
    let e = error_of(&robot(&body));
    assert!(e.contains("`c`") && e.contains("two joints"), "{e}");
}

#[test]
fn two_roots() {
    let e = error_of(&robot(&format!(
        r#"<link name="a">{LINK}</link><link name="b">{LINK}</link>"#
    )));
    assert!(e.contains("root") && e.contains('a') && e.contains('b'), "{e}");
}

#[test]
fn unresolvable_package_path_is_an_error_only_where_the_mesh_is_used() {
    // The robot loads (dynamics needs no mesh); the mesh carries why it did not resolve.
    let body = r#"<link name="a"><visual><geometry><mesh filename="package://no_such_pkg/meshes/a.stl"/></geometry></visual></link>"#;
    let r = Robot::from_urdf_str(&robot(body), None).unwrap();
    match &r.links[0].visuals[0].geometry {
        invar_robot::Geometry::Mesh { uri, path, .. } => {
            let e = path.as_ref().unwrap_err();
            assert_eq!(uri, "package://no_such_pkg/meshes/a.stl");
            assert!(
                matches!(&e.reason, invar_robot::ResolveError::PackageNotFound { package, .. } if package == "no_such_pkg"),
                "{e}"
            );
        }
        g => panic!("unexpected {g:?}"),
    }
}

#[test]
fn package_path_resolves_next_to_the_urdf() {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("invar-pkg-{}", std::process::id()));
    let pkg = dir.join("my_robot");
    std::fs::create_dir_all(pkg.join("meshes")).unwrap();
    std::fs::create_dir_all(pkg.join("urdf")).unwrap();
    std::fs::write(pkg.join("meshes/a.stl"), b"solid a\nendsolid a\n").unwrap();
    let urdf = pkg.join("urdf/r.urdf");
    std::fs::write(
        &urdf,
        robot(r#"<link name="a"><visual><geometry><mesh filename="package://my_robot/meshes/a.stl"/></geometry></visual></link>"#),
    )
    .unwrap();
    let r = Robot::from_urdf_file(&urdf).unwrap();
    match &r.links[0].visuals[0].geometry {
        invar_robot::Geometry::Mesh { path, .. } => {
            assert!(path.as_ref().unwrap().ends_with("my_robot/meshes/a.stl"))
        }
        g => panic!("unexpected {g:?}"),
    }
    // With an empty host (`package:///`, as the published Talos writes it): the same file. With
    // no package name after it: an error naming why.
    for (uri, want) in [
        ("package:///my_robot/meshes/a.stl", Ok(pkg.join("meshes/a.stl"))),
        ("package:////meshes/a.stl", Err("the package name is empty")),
    ] {
        let got = invar_robot::resolve_resource(uri, Some(&pkg.join("urdf")));
        match want {
            Ok(p) => assert_eq!(got.unwrap(), p, "{uri}"),
            Err(e) => assert_eq!(got.unwrap_err().to_string(), e, "{uri}"),
        }
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn unsupported_joint_type() {
    let body = format!(
        r#"<link name="a">{LINK}</link><link name="b">{LINK}</link>
        <joint name="fl" type="floating"><parent link="a"/><child link="b"/></joint>"#
    );
    let e = error_of(&robot(&body));
    assert!(e.contains("`fl`") && e.contains("floating"), "{e}");
}

#[test]
fn zero_axis() {
    let body = format!(
        r#"<link name="a">{LINK}</link><link name="b">{LINK}</link>
        <joint name="z" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 0"/>
        <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>"#
    );
    let e = error_of(&robot(&body));
    assert!(e.contains("`z`") && e.contains("axis"), "{e}");
}

#[test]
fn inverted_limits() {
    let body = format!(
        r#"<link name="a">{LINK}</link><link name="b">{LINK}</link>
        <joint name="l" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/>
        <limit lower="1" upper="-1" effort="1" velocity="1"/></joint>"#
    );
    let e = error_of(&robot(&body));
    assert!(e.contains("`l`") && e.contains("limits"), "{e}");
}

#[test]
fn unphysical_inertia() {
    let body = r#"<link name="a"><inertial><mass value="1"/><inertia ixx="1" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>"#;
    let e = error_of(&robot(body));
    assert!(e.contains("`a`") && e.contains("triangle"), "{e}");
    let body = r#"<link name="a"><inertial><mass value="-1"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial></link>"#;
    let e = error_of(&robot(body));
    assert!(e.contains("`a`") && e.contains("mass"), "{e}");
}

#[test]
fn a_movable_side_branch_is_locked_and_an_ambiguous_tool_refused() {
    let body = format!(
        r#"<link name="r"/><link name="a">{LINK}</link><link name="b">{LINK}</link><link name="c">{LINK}</link><link name="d">{LINK}</link>{}{}{}{}"#,
        joint("ra", "r", "a"),
        joint("ab", "a", "b"),
        joint("rc", "r", "c"),
        joint("cd", "c", "d")
    );
    let e = error_of(&robot(&body));
    assert!(e.contains("ambiguous") && e.contains("b, d"), "{e}");
    let r = Robot::from_urdf_str(&robot(&body), None).unwrap();
    let c = r.serial_chain(Some("b")).unwrap();
    assert_eq!(c.dof(), 2);
    let names: Vec<&str> = c.locked.iter().map(|(j, _)| r.joints[*j].name.as_str()).collect();
    assert_eq!(names, ["rc", "cd"]);
    assert!(r.serial_chain(Some("nope")).unwrap_err().to_string().contains("nope"));
}

#[test]
fn shipped_robot_loads() {
    let r = Robot::from_urdf_file(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../robots/vishard3/vishard3.urdf"
    ))
    .unwrap();
    let chain = r.serial_chain(None).unwrap();
    assert_eq!(chain.dof(), 3);
    assert_eq!(r.links[chain.tool_link].name, "tool");
    assert!(
        r.joints
            .iter()
            .filter(|j| j.kind.is_movable())
            .all(|j| j.limits.effort == 11.0)
    );
}

#[test]
fn overflowing_values_are_refused() {
    // Finite, but their squares overflow the model's arithmetic (mass 1e308 printed NaN dynamics).
    let heavy = r#"<link name="a"><inertial><mass value="1e308"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial></link>"#;
    let e = error_of(&robot(heavy));
    assert!(e.contains("`a`") && e.contains("at most 1e6 kg"), "{e}");
    let far = format!(
        r#"<link name="a">{LINK}</link><link name="b">{LINK}</link>
        <joint name="j" type="revolute"><origin xyz="1e308 0 0"/><parent link="a"/><child link="b"/><axis xyz="0 0 1"/>
        <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>"#
    );
    let e = error_of(&robot(&far));
    assert!(e.contains("`j`") && e.contains("beyond ±1000 m"), "{e}");
    let strong = joint("k", "a", "b").replace("effort=\"1\"", "effort=\"1e300\"");
    let e = error_of(&robot(&format!(
        r#"<link name="a">{LINK}</link><link name="b">{LINK}</link>{strong}"#
    )));
    assert!(e.contains("`k`") && e.contains("within ±1e9"), "{e}");
}

#[test]
fn mimic_joints_lock_with_their_leader_off_the_chain_only() {
    // A gripper of two fingers, the second mimicking the first, beside the arm's joint.
    let body = format!(
        r#"<link name="a"/><link name="arm">{LINK}</link><link name="f1">{LINK}</link><link name="f2">{LINK}</link>{}
        <joint name="g1" type="prismatic"><parent link="arm"/><child link="f1"/><axis xyz="1 0 0"/>
        <limit lower="0" upper="0.04" effort="1" velocity="1"/></joint>
        <joint name="g2" type="prismatic"><parent link="arm"/><child link="f2"/><axis xyz="1 0 0"/>
        <limit lower="-0.04" upper="0" effort="1" velocity="1"/><mimic joint="g1" multiplier="-1"/></joint>"#,
        joint("j", "a", "arm")
    );
    let r = Robot::from_urdf_str(&robot(&body), None).unwrap();
    let spec = |lock: &[(&str, f64)], tool: &str| invar_robot::ChainSpec {
        tool: Some(tool.into()),
        locked: lock.iter().map(|(n, q)| (n.to_string(), *q)).collect(),
        ..Default::default()
    };
    let c = r.chain(&spec(&[("g1", 0.03)], "arm")).unwrap();
    assert_eq!(c.locked, vec![(1, 0.03), (2, -0.03)]);
    // Locking the follower, or a chain through either finger, is refused by name.
    let e = r.chain(&spec(&[("g2", -0.01)], "arm")).unwrap_err().to_string();
    assert!(e.contains("`g2` mimics `g1`: lock `g1` instead"), "{e}");
    let e = r.chain(&spec(&[], "f2")).unwrap_err().to_string();
    assert!(e.contains("`g2` mimics `g1`") && e.contains("on the chain"), "{e}");
    // An unknown leader is named.
    let bad = body.replace(r#"mimic joint="g1""#, r#"mimic joint="nowhere""#);
    let r = Robot::from_urdf_str(&robot(&bad), None).unwrap();
    let e = r.chain(&spec(&[], "arm")).unwrap_err().to_string();
    assert!(e.contains("`g2` mimics `nowhere`, which does not exist"), "{e}");
}

#[test]
fn a_long_chain_loads_in_linear_time() {
    // 20 000 links in a line: the tree walk used to scan every joint for every link (15 s for
    // 10 000). Not timed (no timed tests): the walk is linear by construction; this loads it.
    let n = 20_000;
    let mut body = String::from(r#"<link name="l0"/>"#);
    for i in 1..=n {
        body.push_str(&format!(
            r#"<link name="l{i}"/><joint name="j{i}" type="fixed"><parent link="l{}"/><child link="l{i}"/></joint>"#,
            i - 1
        ));
    }
    let r = Robot::from_urdf_str(&robot(&body), None).unwrap();
    assert_eq!(r.links.len(), n + 1);
}

#[test]
fn collada_visuals_and_stl_collisions_of_the_published_arms_agree() {
    // Independent check of the COLLADA reader: each Panda and UR5 link's visual (COLLADA) and
    // collision (STL, published separately) meshes span the same box to within 1.5 cm.
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../../robots/example-robot-data/robots");
    let one = nalgebra::Vector3::repeat(1.0);
    let bounds = |path: &str| {
        let v = invar_robot::mesh_vertices(std::path::Path::new(path), &one).unwrap();
        let lo = v
            .iter()
            .fold(nalgebra::Vector3::repeat(f64::INFINITY), |a, p| a.inf(&p.coords));
        let hi = v
            .iter()
            .fold(nalgebra::Vector3::repeat(f64::NEG_INFINITY), |a, p| a.sup(&p.coords));
        (lo, hi)
    };
    let mut checked = 0;
    for (dir, visual, collision, names) in [
        (
            "panda_description/meshes",
            "visual",
            "collision",
            &[
                "link0", "link1", "link2", "link3", "link4", "link5", "link6", "link7", "hand",
            ][..],
        ),
        (
            "ur_description/meshes/ur5",
            "visual",
            "collision",
            &["base", "shoulder", "upperarm", "forearm", "wrist1", "wrist2", "wrist3"][..],
        ),
    ] {
        for n in names {
            let (vl, vh) = bounds(&format!("{root}/{dir}/{visual}/{n}.dae"));
            let (cl, ch) = bounds(&format!("{root}/{dir}/{collision}/{n}.stl"));
            let off = (vl - cl).amax().max((vh - ch).amax());
            assert!(off < 0.015, "{dir}/{n}: visual {vl:?}–{vh:?}, collision {cl:?}–{ch:?}");
            checked += 1;
        }
    }
    assert_eq!(checked, 16);
}

/// A negative scale mirrors a mesh (URDFs share one file between left and right parts, as
/// Pinocchio and MuJoCo read them): the vertices are those of the unmirrored mesh with that
/// axis negated; a zero scale is refused, naming the element.
#[test]
fn a_negative_mesh_scale_mirrors_the_mesh() {
    let stl = format!(
        "{}/../../robots/example-robot-data/robots/panda_description/meshes/collision/link0.stl",
        env!("CARGO_MANIFEST_DIR")
    );
    let with = |scale: &str| {
        robot(&format!(
            r#"<link name="a"><collision><geometry><mesh filename="{stl}" scale="{scale}"/></geometry></collision></link>"#
        ))
    };
    let vertices = |scale: &str| {
        let r = Robot::from_urdf_str(&with(scale), None).unwrap();
        match &r.links[0].collisions[0].geometry {
            invar_robot::Geometry::Mesh { path, scale, .. } => {
                invar_robot::mesh_vertices(path.as_ref().unwrap(), scale).unwrap()
            }
            g => panic!("unexpected {g:?}"),
        }
    };
    let plain = vertices("1 1 1");
    let mirrored = vertices("1 -1 1");
    assert_eq!(plain.len(), mirrored.len());
    assert!(plain.iter().any(|p| p.y.abs() > 1e-3), "the mesh has extent in y");
    for (p, m) in plain.iter().zip(&mirrored) {
        assert_eq!((m.x, m.y, m.z), (p.x, -p.y, p.z));
    }
    let e = error_of(&with("1 0 1"));
    assert!(e.contains("scale y") && e.contains("must be non-zero"), "{e}");
}
