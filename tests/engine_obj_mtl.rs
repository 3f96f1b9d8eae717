//! OBJ/MTL loading: each MTL statement maps to the material the scene format documents, and the
//! scene file can override them.

use cesta::bsdf::Model;
use glam::Vec3A;

const MTL: &str = "\
newmtl matte\nKd 0.5 0.25 0.125\nillum 1\n\
newmtl shiny\nKd 0.2 0.2 0.2\nKs 0.5 0.5 0.5\nNs 40\nillum 2\n\
newmtl chrome\nKs 0.9 0.9 0.9\nillum 3\n\
newmtl glass\nNi 1.45\nillum 7\n\
newmtl lamp\nKd 0 0 0\nKe 4 5 6\n";

fn obj() -> String {
    let mut s = String::from("mtllib test.mtl\n");
    for (i, m) in ["matte", "shiny", "chrome", "glass", "lamp"].iter().enumerate() {
        let x = i as f32 * 2.0;
        s += &format!("o {m}\nv {x} 0 0\nv {} 0 0\nv {x} 1 0\nusemtl {m}\nf {} {} {}\n", x + 1.0, 3 * i + 1, 3 * i + 2, 3 * i + 3);
    }
    s
}

fn scene_with(object_extra: &str, materials: &str) -> cesta::scene::Scene {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("cesta-obj-{}-{}", std::process::id(), object_extra.len() + materials.len()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("test.mtl"), MTL).unwrap();
    std::fs::write(dir.join("test.obj"), obj()).unwrap();
    let text = format!(
        "[camera]\nposition = [0.0, -5.0, 0.5]\nforward = [0.0, 1.0, 0.0]\nup = [0.0, 0.0, 1.0]\nfov = 45.0\nresolution = [8, 8]\n\n{materials}\n[[objects]]\ntype = \"obj\"\nfile = \"test.obj\"\n{object_extra}\n"
    );
    let path = dir.join("scene.toml");
    std::fs::write(&path, &text).unwrap();
    let s = cesta::load::load(&path).unwrap_or_else(|e| panic!("{e}"));
    let _ = std::fs::remove_dir_all(&dir);
    s
}

fn model(s: &cesta::scene::Scene, name: &str) -> Model {
    s.materials.iter().find(|m| m.name.ends_with(name)).unwrap_or_else(|| panic!("no material {name}")).model.clone()
}

#[test]
fn mtl_statements_map_to_materials() {
    let s = scene_with("", "");
    assert_eq!(model(&s, ":matte"), Model::Diffuse { albedo: Vec3A::new(0.5, 0.25, 0.125) });
    assert_eq!(model(&s, ":shiny"), Model::Phong { diffuse: Vec3A::splat(0.2), specular: Vec3A::splat(0.5), exponent: 40.0 });
    assert_eq!(model(&s, ":chrome"), Model::Mirror { reflectance: Vec3A::splat(0.9) });
    assert_eq!(model(&s, ":glass"), Model::Dielectric { ior: 1.45, ior_outside: 1.0 });
    // Ke makes the triangle an area light with that radiance.
    assert_eq!(s.info.area_lights, 1);
    match &s.lights[0] {
        cesta::light::Light::Triangle { radiance, .. } => assert_eq!(*radiance, Vec3A::new(4.0, 5.0, 6.0)),
        l => panic!("expected an emissive triangle, got {l:?}"),
    }
    assert!(s.info.diffuse && s.info.glossy && s.info.specular);
}

#[test]
fn scene_file_overrides_mtl() {
    let mats = "[materials.red]\ntype = \"diffuse\"\nalbedo = [0.8, 0.1, 0.1]\n\n[materials.gold]\ntype = \"mirror\"\nreflectance = [1.0, 0.8, 0.3]\n";
    // `material` replaces every MTL material.
    let s = scene_with("material = \"red\"", mats);
    assert!(s.info.diffuse && !s.info.glossy && !s.info.specular, "every mesh must use `red`: {:?}", s.info);
    assert_eq!(s.info.area_lights, 1, "Ke still makes the lamp emit");
    // `materials` maps MTL names one by one; `emission` overrides Ke.
    let s = scene_with("materials = { chrome = \"gold\" }\nemission = [0.0, 0.0, 0.0]", mats);
    assert_eq!(model(&s, "gold"), Model::Mirror { reflectance: Vec3A::new(1.0, 0.8, 0.3) });
    assert!(s.materials.iter().all(|m| !m.name.ends_with(":chrome")), "chrome was mapped to gold, not loaded");
    assert_eq!(s.info.area_lights, 0);
}
