//! Exact `line:col` and wording of the parser's errors, and the limits.

use super::*;

fn parse(text: &str) -> Result<SceneDesc> {
    parse_str(Path::new("s.txt"), text, &Limits::default())
}

fn err(text: &str) -> String {
    match parse(text) {
        Ok(_) => panic!("parsed: {text}"),
        Err(e) => e.to_string(),
    }
}

const CAMERA: &str = "OrthographicCamera { center 0 0 10 direction 0 0 -1 up 0 1 0 size 5 }\n";
const MATERIALS: &str = "Materials { numMaterials 1 Material { diffuseColor 1 0 0 } }\n";

fn with_group(group: &str) -> String {
    format!("{CAMERA}{MATERIALS}{group}")
}

#[test]
fn a_minimal_scene_parses() {
    let desc = parse(&with_group("Group { numObjects 1 MaterialIndex 0 Sphere { center 0 0 0 radius 1 } }")).unwrap();
    assert_eq!(desc.objects.len(), 1);
    assert_eq!((desc.objects[0].line, desc.objects[0].col), (3, 38));
    assert_eq!(desc.objects[0].span(&desc.source).to_string(), "s.txt:3:38");
}

#[test]
fn long_and_control_tokens_are_quoted_short_and_escaped() {
    let long = "x".repeat(10_000);
    let message = err(&format!("{CAMERA}{long}"));
    assert!(message.starts_with("s.txt:2:1: expected OrthographicCamera"), "{message}");
    assert!(message.chars().count() < 200, "{message}");
    assert!(message.ends_with(&format!("'{}…'", "x".repeat(40))), "{message}");
    let message = err("\u{0}\u{1b}[2J");
    assert!(message.ends_with(r"found '\0\u{1b}[2J'"), "{message}");
}

#[test]
fn numbers_must_be_finite_and_bounded() {
    for (value, wording) in [
        ("nan", "expected a finite number after 'radius', found 'nan'"),
        ("inf", "expected a finite number after 'radius', found 'inf'"),
        ("1e999", "expected a finite number after 'radius', found '1e999'"),
        ("1e9", "'1e9' after 'radius' is too large: numbers in a scene are limited to ±1e8"),
        ("one", "expected a number after 'radius', found 'one'"),
    ] {
        let message =
            err(&with_group(&format!("Group {{ numObjects 1 MaterialIndex 0 Sphere {{ radius {value} }} }}")));
        assert_eq!(message, format!("s.txt:3:54: {wording}"));
    }
}

#[test]
fn nesting_beyond_the_limit_is_an_error_not_a_stack_overflow() {
    let depth = 200_000;
    let mut text = with_group("");
    text.push_str(&"Group { numObjects 1 ".repeat(depth));
    text.push_str("MaterialIndex 0 Sphere { radius 1 }");
    text.push_str(&" }".repeat(depth));
    let message = err(&text);
    assert!(message.contains("objects nested deeper than 128 levels"), "{message}");
    let transforms =
        with_group(&format!("Group {{ numObjects 1 {} Sphere {{ radius 1 }} }}", "Transform { ".repeat(depth)));
    assert!(err(&transforms).contains("nested deeper than 128 levels"));
}

#[test]
fn composed_transforms_must_stay_invertible() {
    let nested = "Transform { UniformScale 0.001 ".repeat(3);
    let text = with_group(&format!(
        "Group {{ numObjects 1 MaterialIndex 0 {nested}{nested} Sphere {{ radius 1 }} }} }} }} }} }} }} }}"
    ));
    assert!(err(&text).contains("the transforms down to here scale by more than 1e8"), "{}", err(&text));
    let two = "Transform { UniformScale 0.01 ".repeat(2);
    assert!(
        parse(&with_group(&format!("Group {{ numObjects 1 MaterialIndex 0 {two} Sphere {{ radius 1 }} }} }} }}")))
            .is_ok()
    );
}

#[test]
fn limits_on_primitives_are_enforced_through_the_api() {
    let limits = Limits { max_primitives: 10, ..Limits::default() };
    let spheres = "Sphere { radius 1 } ".repeat(11);
    let text = with_group(&format!("Group {{ numObjects 11 MaterialIndex 0 {spheres} }}"));
    let message = parse_str(Path::new("s.txt"), &text, &limits).unwrap_err().to_string();
    assert!(message.contains("numObjects 11 exceeds the limit of 10"), "{message}");
    let text = with_group(&format!("Group {{ numObjects 10 MaterialIndex 0 {spheres} }}"));
    let message = parse_str(Path::new("s.txt"), &text, &limits).unwrap_err().to_string();
    assert!(message.contains("more objects than numObjects 10"), "{message}");
}

#[test]
fn a_kilobyte_mesh_name_gives_a_short_message() {
    // Found by `cargo fuzz run scene`: the name was echoed twice, whole.
    let name = "m".repeat(3000);
    let text = with_group(&format!("Group {{ numObjects 1 MaterialIndex 0 TriangleMesh {{ obj_file {name} }} }}"));
    let message = err(&text);
    assert!(message.starts_with("s.txt:3:62: cannot load mesh 'mmmm"), "{message}");
    assert!(message.chars().count() < 400, "{message}");
}
