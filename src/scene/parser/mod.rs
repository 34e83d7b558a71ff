//! The course scene parser: tokens → [`SceneDesc`], with every check the course
//! format implies (counts, material indices, camera sanity, transform invertibility).
//!
//! Recursive descent with an explicit nesting limit, so a file of 200 000 nested
//! groups is a clear error instead of a stack overflow.

use super::lexer::{Lexer, Token};
use super::obj;
use super::{CameraDesc, LightDesc, Material, Mesh, Object, Projection, SceneDesc, Shape};
use crate::error::{Error, Result, Span};
use glam::{DMat4, DVec3, DVec4, Vec3};
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Bounds that keep a hostile scene from exhausting the machine.
#[derive(Debug, Clone, Copy)]
pub struct Limits {
    /// Deepest nesting of `Group`/`Transform` blocks.
    pub max_depth: usize,
    /// Most primitives (objects plus mesh triangles) in one scene.
    pub max_primitives: usize,
    /// Largest scene or OBJ file, in bytes.
    pub max_file_bytes: u64,
}

impl Default for Limits {
    fn default() -> Self {
        Limits { max_depth: 128, max_primitives: 20_000_000, max_file_bytes: 2 << 30 }
    }
}

/// Keywords of later course assignments that this renderer does not model.
const LATER_ASSIGNMENTS: &[&str] = &[
    "Checkerboard",
    "Noise",
    "Marble",
    "Wood",
    "BezierCurve",
    "BSplineCurve",
    "SurfaceOfRevolution",
    "BezierPatch",
    "ParticleSystem",
    "System",
    "Grid",
    "TriangleNet",
];

/// Reads and parses a scene file and the meshes it names.
pub fn parse_file(path: &Path, limits: &Limits) -> Result<SceneDesc> {
    let text = obj::read_text(path, limits.max_file_bytes)?;
    parse_str(path, &text, limits)
}

/// Parses scene text as if read from `path` (meshes resolve next to it).
pub fn parse_str(path: &Path, text: &str, limits: &Limits) -> Result<SceneDesc> {
    let mut parser = Parser {
        lex: Lexer::new(path, text),
        dir: path.parent().map(Path::to_path_buf).unwrap_or_default(),
        limits: *limits,
        current_material: None,
        material_uses: Vec::new(),
        objects: Vec::new(),
        primitives: 0,
        meshes: HashMap::new(),
    };
    parser.scene()
}

struct Parser<'a> {
    lex: Lexer<'a>,
    dir: PathBuf,
    limits: Limits,
    current_material: Option<usize>,
    material_uses: Vec<(usize, Span)>,
    objects: Vec<Object>,
    primitives: usize,
    meshes: HashMap<PathBuf, Arc<Mesh>>,
}

fn describe(token: &Token<'_>) -> String {
    format!("'{}'", token.text)
}

impl<'a> Parser<'a> {
    fn error(&self, token: &Token<'_>, message: impl Into<String>) -> Error {
        Error::at(&self.lex.span(token), message)
    }

    fn scene(&mut self) -> Result<SceneDesc> {
        let mut camera = None;
        let mut background = Vec3::splat(0.5);
        let mut ambient = Vec3::ZERO;
        let mut lights = None;
        let mut materials: Option<Vec<Material>> = None;
        let mut group_seen = false;
        while let Some(token) = self.lex.next_token() {
            match token.text {
                "OrthographicCamera" | "PerspectiveCamera" => {
                    if camera.is_some() {
                        return Err(self.error(&token, "a second camera: a scene has exactly one"));
                    }
                    camera = Some(self.camera(&token)?);
                }
                "Lights" => {
                    if lights.is_some() {
                        return Err(self.error(&token, "a second Lights block"));
                    }
                    lights = Some(self.lights()?);
                }
                "Background" => (background, ambient) = self.background(background, ambient)?,
                "Materials" => {
                    if materials.is_some() {
                        return Err(self.error(&token, "a second Materials block"));
                    }
                    materials = Some(self.materials()?);
                }
                "Group" => {
                    if group_seen {
                        return Err(self.error(&token, "a second top-level Group: a scene has exactly one"));
                    }
                    group_seen = true;
                    self.group(DMat4::IDENTITY, 1)?;
                }
                other if LATER_ASSIGNMENTS.contains(&other) => {
                    return Err(self.error(&token, format!("'{other}' (a later course assignment) is not supported")));
                }
                _ => {
                    return Err(self.error(
                        &token,
                        format!(
                            "expected OrthographicCamera, PerspectiveCamera, Lights, Background, Materials or Group, found {}",
                            describe(&token)
                        ),
                    ));
                }
            }
        }
        let end = self.lex.end_span();
        let camera = camera
            .ok_or_else(|| Error::at(&end, "the scene has no camera (OrthographicCamera or PerspectiveCamera)"))?;
        if !group_seen {
            return Err(Error::at(&end, "the scene has no Group of objects"));
        }
        let materials = materials.unwrap_or_default();
        for (index, span) in &self.material_uses {
            if *index >= materials.len() {
                return Err(Error::at(
                    span,
                    format!("MaterialIndex {index} is out of range: the scene has {} materials", materials.len()),
                ));
            }
        }
        let lights: Vec<LightDesc> = lights.unwrap_or_default();
        let mut warnings = Vec::new();
        if lights.is_empty() {
            warnings.push("the scene has no lights: ambient light set to (1, 1, 1), as the course does".to_string());
            ambient = Vec3::ONE;
        }
        Ok(SceneDesc {
            source: self.lex.file().to_path_buf(),
            camera,
            background,
            ambient,
            lights,
            materials,
            objects: std::mem::take(&mut self.objects),
            warnings,
        })
    }

    // ---- token helpers -------------------------------------------------------------

    fn open(&mut self, after: &str) -> Result<()> {
        let token = self.lex.expect_any(&format!("'{{' after '{after}'"))?;
        if token.text != "{" {
            return Err(self.error(&token, format!("expected '{{' after '{after}', found {}", describe(&token))));
        }
        Ok(())
    }

    fn number(&mut self, after: &str) -> Result<f64> {
        let token = self.lex.expect_any(&format!("a number after '{after}'"))?;
        match token.text.parse::<f64>() {
            Ok(value) if value.is_finite() => Ok(value),
            Ok(_) => {
                Err(self.error(&token, format!("expected a finite number after '{after}', found {}", describe(&token))))
            }
            Err(_) => Err(self.error(&token, format!("expected a number after '{after}', found {}", describe(&token)))),
        }
    }

    fn vec3(&mut self, after: &str) -> Result<DVec3> {
        Ok(DVec3::new(self.number(after)?, self.number(after)?, self.number(after)?))
    }

    fn color(&mut self, after: &str) -> Result<Vec3> {
        Ok(self.vec3(after)?.as_vec3())
    }

    fn unit(&mut self, after: &str) -> Result<DVec3> {
        let token = self.lex.peek();
        let v = self.vec3(after)?;
        let length = v.length();
        if !(length > 0.0) || !length.is_finite() {
            let token = token.ok_or_else(|| Error::at(&self.lex.end_span(), "unexpected end of file"))?;
            return Err(self.error(&token, format!("'{after}' must not be a zero vector")));
        }
        Ok(v / length)
    }

    fn count(&mut self, keyword: &str) -> Result<(usize, Span)> {
        let token = self.lex.expect_any(&format!("'{keyword}'"))?;
        if token.text != keyword {
            return Err(self.error(&token, format!("expected '{keyword}', found {}", describe(&token))));
        }
        let value = self.lex.expect_any(&format!("a count after '{keyword}'"))?;
        let span = self.lex.span(&value);
        match value.text.parse::<u64>() {
            Ok(n) if n <= self.limits.max_primitives as u64 => Ok((n as usize, span)),
            Ok(n) => {
                Err(Error::at(&span, format!("{keyword} {n} exceeds the limit of {}", self.limits.max_primitives)))
            }
            Err(_) => Err(Error::at(
                &span,
                format!("expected a non-negative whole number after '{keyword}', found {}", describe(&value)),
            )),
        }
    }

    /// Reads `key value` pairs until `}`, handing each key to `field`.
    fn fields(&mut self, block: &str, mut field: impl FnMut(&mut Self, &Token<'a>) -> Result<bool>) -> Result<()> {
        loop {
            let token = self.lex.expect_any(&format!("a field of '{block}' or '}}'"))?;
            if token.text == "}" {
                return Ok(());
            }
            if !field(self, &token)? {
                return Err(self.error(&token, format!("unknown field {} in '{block}'", describe(&token))));
            }
        }
    }

    // ---- blocks --------------------------------------------------------------------

    fn camera(&mut self, keyword: &Token<'a>) -> Result<CameraDesc> {
        let perspective = keyword.text == "PerspectiveCamera";
        self.open(keyword.text)?;
        let (mut center, mut direction, mut up, mut extent) = (None, None, None, None);
        let extent_name = if perspective { "angle" } else { "size" };
        self.fields(keyword.text, |p, t| {
            match t.text {
                "center" => center = Some(p.vec3("center")?),
                "direction" => direction = Some(p.unit("direction")?),
                "up" => up = Some((p.unit("up")?, p.lex.span(t))),
                name if name == extent_name => extent = Some((p.number(name)?, p.lex.span(t))),
                _ => return Ok(false),
            }
            Ok(true)
        })?;
        let here = self.lex.span(keyword);
        let missing = |what: &str| Error::at(&here, format!("{} has no '{what}'", keyword.text));
        let center = center.ok_or_else(|| missing("center"))?;
        let direction = direction.ok_or_else(|| missing("direction"))?;
        let (up, up_span) = up.ok_or_else(|| missing("up"))?;
        let (extent, extent_span) = extent.ok_or_else(|| missing(extent_name))?;
        let horizontal = direction.cross(up);
        if horizontal.length() < 1e-9 {
            return Err(Error::at(&up_span, "'up' is parallel to 'direction'"));
        }
        let screen_up = horizontal.normalize().cross(direction).normalize();
        let projection = if perspective {
            if !(extent > 0.0 && extent < 180.0) {
                return Err(Error::at(&extent_span, format!("angle {extent} is outside (0, 180) degrees")));
            }
            Projection::Perspective { angle_deg: extent }
        } else {
            if !(extent > 0.0) {
                return Err(Error::at(&extent_span, format!("size {extent} must be positive")));
            }
            Projection::Orthographic { size: extent }
        };
        Ok(CameraDesc { center, direction, up: screen_up, projection })
    }

    fn background(&mut self, mut color: Vec3, mut ambient: Vec3) -> Result<(Vec3, Vec3)> {
        self.open("Background")?;
        self.fields("Background", |p, t| {
            match t.text {
                "color" => color = p.color("color")?,
                "ambientLight" => ambient = p.color("ambientLight")?,
                _ => return Ok(false),
            }
            Ok(true)
        })?;
        Ok((color, ambient))
    }

    fn lights(&mut self) -> Result<Vec<LightDesc>> {
        self.open("Lights")?;
        let (count, count_span) = self.count("numLights")?;
        let mut lights = Vec::new();
        loop {
            let token = self.lex.expect_any("a light or '}'")?;
            match token.text {
                "}" => break,
                "DirectionalLight" => lights.push(self.directional_light()?),
                "PointLight" => lights.push(self.point_light(&token)?),
                _ => {
                    return Err(self.error(
                        &token,
                        format!("expected DirectionalLight, PointLight or '}}', found {}", describe(&token)),
                    ));
                }
            }
            if lights.len() > count {
                return Err(self.error(&token, format!("more lights than numLights {count}")));
            }
        }
        if lights.len() != count {
            return Err(Error::at(&count_span, format!("numLights is {count} but the block holds {}", lights.len())));
        }
        Ok(lights)
    }

    fn directional_light(&mut self) -> Result<LightDesc> {
        self.open("DirectionalLight")?;
        let (mut direction, mut color) = (DVec3::new(0.0, 0.0, -1.0), Vec3::ONE);
        self.fields("DirectionalLight", |p, t| {
            match t.text {
                "direction" => direction = p.unit("direction")?,
                "color" => color = p.color("color")?,
                _ => return Ok(false),
            }
            Ok(true)
        })?;
        Ok(LightDesc::Directional { direction, color })
    }

    fn point_light(&mut self, keyword: &Token<'a>) -> Result<LightDesc> {
        self.open("PointLight")?;
        let (mut position, mut color, mut attenuation) = (DVec3::ZERO, Vec3::ONE, [1.0, 0.0, 0.0]);
        let mut attenuation_span = self.lex.span(keyword);
        self.fields("PointLight", |p, t| {
            match t.text {
                "position" => position = p.vec3("position")?,
                "color" => color = p.color("color")?,
                "attenuation" => {
                    attenuation_span = p.lex.span(t);
                    attenuation = p.vec3("attenuation")?.to_array();
                }
                _ => return Ok(false),
            }
            Ok(true)
        })?;
        if attenuation.iter().any(|&a| a < 0.0) || attenuation.iter().all(|&a| a == 0.0) {
            return Err(Error::at(&attenuation_span, "attenuation must be three non-negative numbers, not all zero"));
        }
        Ok(LightDesc::Point { position, color, attenuation })
    }

    fn materials(&mut self) -> Result<Vec<Material>> {
        self.open("Materials")?;
        let (count, count_span) = self.count("numMaterials")?;
        let mut materials = Vec::new();
        loop {
            let token = self.lex.expect_any("a material or '}'")?;
            match token.text {
                "}" => break,
                "Material" | "PhongMaterial" => materials.push(self.material(token.text)?),
                other if LATER_ASSIGNMENTS.contains(&other) => {
                    return Err(self.error(&token, format!("'{other}' (a later course assignment) is not supported")));
                }
                _ => {
                    return Err(self.error(
                        &token,
                        format!("expected Material, PhongMaterial or '}}', found {}", describe(&token)),
                    ));
                }
            }
            if materials.len() > count {
                return Err(self.error(&token, format!("more materials than numMaterials {count}")));
            }
        }
        if materials.len() != count {
            return Err(Error::at(
                &count_span,
                format!("numMaterials is {count} but the block holds {}", materials.len()),
            ));
        }
        Ok(materials)
    }

    fn material(&mut self, keyword: &str) -> Result<Material> {
        self.open(keyword)?;
        let mut m = Material::default();
        self.fields(keyword, |p, t| {
            match t.text {
                "diffuseColor" => m.diffuse = p.color("diffuseColor")?,
                "specularColor" => m.specular = p.color("specularColor")?,
                "reflectiveColor" => m.reflective = p.color("reflectiveColor")?,
                "transparentColor" => m.transparent = p.color("transparentColor")?,
                "exponent" => m.exponent = p.number("exponent")? as f32,
                "indexOfRefraction" => {
                    let ior = p.number("indexOfRefraction")?;
                    if !(ior > 0.0) {
                        return Err(p.error(t, format!("indexOfRefraction {ior} must be positive")));
                    }
                    m.ior = ior as f32;
                }
                _ => return Ok(false),
            }
            Ok(true)
        })?;
        Ok(m)
    }

    fn group(&mut self, world_from_group: DMat4, depth: usize) -> Result<()> {
        self.open("Group")?;
        let (count, count_span) = self.count("numObjects")?;
        let mut seen = 0usize;
        loop {
            let token = self.lex.expect_any("an object, MaterialIndex or '}'")?;
            match token.text {
                "}" => break,
                "MaterialIndex" | "materialIndex" => {
                    let value = self.lex.expect_any("a material index")?;
                    let span = self.lex.span(&value);
                    let index = value.text.parse::<usize>().map_err(|_| {
                        Error::at(
                            &span,
                            format!(
                                "expected a material index (a whole number) after 'MaterialIndex', found {}",
                                describe(&value)
                            ),
                        )
                    })?;
                    self.material_uses.push((index, span));
                    self.current_material = Some(index);
                }
                _ => {
                    seen += 1;
                    if seen > count {
                        return Err(self.error(&token, format!("more objects than numObjects {count}")));
                    }
                    self.object(&token, world_from_group, depth)?;
                }
            }
        }
        if seen != count {
            return Err(Error::at(&count_span, format!("numObjects is {count} but the group holds {seen}")));
        }
        Ok(())
    }

    fn object(&mut self, keyword: &Token<'a>, world_from_parent: DMat4, depth: usize) -> Result<()> {
        if depth > self.limits.max_depth {
            return Err(self.error(keyword, format!("objects nested deeper than {} levels", self.limits.max_depth)));
        }
        let shape = match keyword.text {
            "Group" => return self.group(world_from_parent, depth + 1),
            "Transform" => return self.transform(keyword, world_from_parent, depth + 1),
            "Sphere" => self.sphere(keyword)?,
            "Plane" => self.plane()?,
            "Triangle" => self.triangle()?,
            "TriangleMesh" => self.mesh(keyword)?,
            other if LATER_ASSIGNMENTS.contains(&other) => {
                return Err(self.error(keyword, format!("'{other}' (a later course assignment) is not supported")));
            }
            _ => {
                return Err(self.error(
                    keyword,
                    format!(
                        "expected an object (Group, Transform, Sphere, Plane, Triangle, TriangleMesh) or MaterialIndex, found {}",
                        describe(keyword)
                    ),
                ));
            }
        };
        let material = self.current_material.ok_or_else(|| {
            self.error(keyword, format!("'{}' comes before any MaterialIndex: it has no material", keyword.text))
        })?;
        self.primitives += match &shape {
            Shape::Mesh(mesh) => mesh.triangles.len().max(1),
            _ => 1,
        };
        if self.primitives > self.limits.max_primitives {
            return Err(
                self.error(keyword, format!("the scene holds more than {} primitives", self.limits.max_primitives))
            );
        }
        self.objects.push(Object {
            shape,
            world_from_object: world_from_parent,
            material,
            span: self.lex.span(keyword),
        });
        Ok(())
    }

    fn sphere(&mut self, keyword: &Token<'a>) -> Result<Shape> {
        self.open("Sphere")?;
        let (mut center, mut radius) = (DVec3::ZERO, None);
        self.fields("Sphere", |p, t| {
            match t.text {
                "center" => center = p.vec3("center")?,
                "radius" => {
                    let r = p.number("radius")?;
                    if !(r > 0.0) {
                        return Err(p.error(t, format!("radius {r} must be positive")));
                    }
                    radius = Some(r);
                }
                _ => return Ok(false),
            }
            Ok(true)
        })?;
        let radius = radius.ok_or_else(|| self.error(keyword, "Sphere has no radius"))?;
        Ok(Shape::Sphere { center, radius })
    }

    fn plane(&mut self) -> Result<Shape> {
        self.open("Plane")?;
        let (mut normal, mut offset) = (DVec3::Y, 0.0);
        self.fields("Plane", |p, t| {
            match t.text {
                "normal" => normal = p.unit("normal")?,
                "offset" => offset = p.number("offset")?,
                _ => return Ok(false),
            }
            Ok(true)
        })?;
        Ok(Shape::Plane { normal, offset })
    }

    fn triangle(&mut self) -> Result<Shape> {
        self.open("Triangle")?;
        let mut vertices = [DVec3::ZERO; 3];
        self.fields("Triangle", |p, t| {
            match t.text {
                "vertex0" => vertices[0] = p.vec3("vertex0")?,
                "vertex1" => vertices[1] = p.vec3("vertex1")?,
                "vertex2" => vertices[2] = p.vec3("vertex2")?,
                _ => return Ok(false),
            }
            Ok(true)
        })?;
        Ok(Shape::Triangle { vertices })
    }

    fn mesh(&mut self, keyword: &Token<'a>) -> Result<Shape> {
        self.open("TriangleMesh")?;
        let mut file = None;
        self.fields("TriangleMesh", |p, t| {
            match t.text {
                "obj_file" => {
                    let name = p.lex.expect_any("a file name after 'obj_file'")?;
                    if name.text == "}" {
                        return Err(p.error(&name, "expected a file name after 'obj_file', found '}'"));
                    }
                    file = Some((name.text.to_string(), p.lex.span(&name)));
                }
                _ => return Ok(false),
            }
            Ok(true)
        })?;
        let (name, span) = file.ok_or_else(|| self.error(keyword, "TriangleMesh has no obj_file"))?;
        let path = self.dir.join(&name);
        if let Some(mesh) = self.meshes.get(&path) {
            return Ok(Shape::Mesh(mesh.clone()));
        }
        let mesh = obj::load(&path, self.limits.max_primitives, self.limits.max_file_bytes)
            .map_err(|e| Error::at(&span, format!("cannot load mesh '{name}': {e}")))?;
        let mesh = Arc::new(mesh);
        self.meshes.insert(path, mesh.clone());
        Ok(Shape::Mesh(mesh))
    }

    fn transform(&mut self, keyword: &Token<'a>, world_from_parent: DMat4, depth: usize) -> Result<()> {
        self.open("Transform")?;
        let mut m = DMat4::IDENTITY;
        loop {
            let token = self.lex.expect_any("a transform operation or an object")?;
            let op = match token.text {
                "Translate" => DMat4::from_translation(self.vec3("Translate")?),
                "Scale" => DMat4::from_scale(self.vec3("Scale")?),
                "UniformScale" => DMat4::from_scale(DVec3::splat(self.number("UniformScale")?)),
                "XRotate" => DMat4::from_rotation_x(self.number("XRotate")?.to_radians()),
                "YRotate" => DMat4::from_rotation_y(self.number("YRotate")?.to_radians()),
                "ZRotate" => DMat4::from_rotation_z(self.number("ZRotate")?.to_radians()),
                "Rotate" => {
                    self.open("Rotate")?;
                    let axis = self.unit("Rotate")?;
                    let degrees = self.number("Rotate")?;
                    self.close("Rotate")?;
                    DMat4::from_axis_angle(axis, degrees.to_radians())
                }
                "Matrix" => {
                    self.open("Matrix")?;
                    let mut rows = [0.0; 16];
                    for value in rows.iter_mut() {
                        *value = self.number("Matrix")?;
                    }
                    self.close("Matrix")?;
                    // Row by row in the file; glam stores columns, so transpose.
                    m = DMat4::from_cols_array(&rows).transpose() * m;
                    continue;
                }
                "}" => return Err(self.error(&token, "Transform has no object")),
                _ => {
                    let det = m.determinant();
                    if !det.is_finite() || det.abs() < 1e-300 || !m.inverse().is_finite() {
                        return Err(
                            self.error(keyword, "the transform is singular (it flattens space): it cannot be inverted")
                        );
                    }
                    if m.row(3) != DVec4::new(0.0, 0.0, 0.0, 1.0) {
                        return Err(self.error(keyword, "the transform is projective (bottom row is not 0 0 0 1)"));
                    }
                    self.object(&token, world_from_parent * m, depth)?;
                    return self.close("Transform");
                }
            };
            m *= op;
        }
    }

    fn close(&mut self, block: &str) -> Result<()> {
        let token = self.lex.expect_any(&format!("'}}' to close '{block}'"))?;
        if token.text != "}" {
            return Err(self.error(&token, format!("expected '}}' to close '{block}', found {}", describe(&token))));
        }
        Ok(())
    }
}
