//! The Rust side of a shader's interface, read from its compiled SPIR-V: each specialization
//! constant's name and id, and the push-constant block's members with their offsets. build.rs
//! writes them as a module per shader, so the host names every constant and fills a
//! `#[repr(C)]` push struct whose layout is the shader's own; a block the host cannot mirror
//! (a member that is not a 32-bit scalar, a gap) fails the build.

use std::collections::BTreeMap;
use std::fmt::Write as _;

/// A push-constant member's scalar type.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Scalar {
    U32,
    I32,
    F32,
}

impl Scalar {
    fn rust(self) -> &'static str {
        match self {
            Scalar::U32 => "u32",
            Scalar::I32 => "i32",
            Scalar::F32 => "f32",
        }
    }
}

/// What one SPIR-V module declares.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Interface {
    /// Specialization constants by id: their names (the workgroup size's are `WORKGROUP_X`…).
    pub constants: BTreeMap<u32, String>,
    /// The push-constant block's members in order, with their offsets.
    pub push: Vec<(String, u32, Scalar)>,
}

/// Reads the interface of a SPIR-V module (as emitted with debug names).
pub fn reflect(spirv: &[u8], name: &str) -> Interface {
    let words: Vec<u32> = spirv.chunks_exact(4).map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]])).collect();
    assert_eq!(words.first(), Some(&0x0723_0203), "{name}: not SPIR-V");
    let text = |ws: &[u32]| -> String {
        let bytes: Vec<u8> = ws.iter().flat_map(|w| w.to_le_bytes()).collect();
        String::from_utf8_lossy(&bytes[..bytes.iter().position(|&b| b == 0).unwrap_or(bytes.len())]).into_owned()
    };
    let (mut names, mut member_names, mut spec_ids, mut offsets) = (BTreeMap::new(), BTreeMap::new(), BTreeMap::new(), BTreeMap::new());
    let (mut structs, mut pointers, mut scalars, mut workgroup, mut composites) =
        (BTreeMap::new(), BTreeMap::new(), BTreeMap::new(), None, BTreeMap::new());
    let mut push_pointer = None;
    let mut i = 5;
    while i < words.len() {
        let (op, count) = (words[i] & 0xffff, (words[i] >> 16) as usize);
        assert!(count > 0 && i + count <= words.len(), "{name}: malformed SPIR-V at word {i}");
        let a = &words[i + 1..i + count];
        match op {
            5 => drop(names.insert(a[0], text(&a[1..]))),
            6 => drop(member_names.insert((a[0], a[1]), text(&a[2..]))),
            // OpDecorate: SpecId (1), BuiltIn (11) WorkgroupSize (25).
            71 if a[1] == 1 => drop(spec_ids.insert(a[0], a[2])),
            71 if a[1] == 11 && a[2] == 25 => workgroup = Some(a[0]),
            // OpMemberDecorate Offset (35).
            72 if a[2] == 35 => drop(offsets.insert((a[0], a[1]), a[3])),
            21 => drop(scalars.insert(a[0], if a[2] == 0 { Scalar::U32 } else { Scalar::I32 })),
            22 if a[1] == 32 => drop(scalars.insert(a[0], Scalar::F32)),
            30 => drop(structs.insert(a[0], a[1..].to_vec())),
            32 => drop(pointers.insert(a[0], a[2])),
            // OpSpecConstantComposite.
            51 => drop(composites.insert(a[1], a[2..].to_vec())),
            // OpVariable in the PushConstant storage class (9).
            59 if a[2] == 9 => push_pointer = Some(a[0]),
            _ => {}
        }
        i += count;
    }
    let mut interface = Interface::default();
    let axes = workgroup.and_then(|w| composites.get(&w)).cloned().unwrap_or_default();
    for (id, spec) in &spec_ids {
        let named = match (names.get(id), axes.iter().position(|a| a == id)) {
            (_, Some(axis)) => format!("WORKGROUP_{}", ["X", "Y", "Z"][axis]),
            (Some(n), None) if !n.is_empty() => n.clone(),
            _ => panic!("{name}: specialization constant {spec} has no name"),
        };
        interface.constants.insert(*spec, named);
    }
    if let Some(block) = push_pointer.and_then(|p| pointers.get(&p)) {
        for (m, ty) in structs[block].iter().enumerate() {
            let member = member_names.get(&(*block, m as u32)).cloned().unwrap_or_else(|| panic!("{name}: push member {m} has no name"));
            let scalar = *scalars.get(ty).unwrap_or_else(|| panic!("{name}: push member {member} is not a 32-bit scalar"));
            let offset = offsets[&(*block, m as u32)];
            assert_eq!(offset, 4 * m as u32, "{name}: push member {member} at offset {offset}, not packed");
            interface.push.push((member, offset, scalar));
        }
    }
    interface
}

/// The Rust module of shader `stem` (its modules' interfaces, which must agree on the push
/// block), with `spirv` the expression of its SPIR-V constant and `variant` its variants' enum.
pub fn module(stem: &str, interfaces: &[Interface], spirv: &str, variant: Option<(&str, usize)>) -> String {
    let push = &interfaces[0].push;
    assert!(interfaces.iter().all(|i| &i.push == push), "glsl/{stem}.comp: its modules' push blocks differ");
    let constants: BTreeMap<u32, String> = interfaces.iter().flat_map(|i| i.constants.clone()).collect();
    let mut out = String::new();
    let w = &mut out;
    writeln!(w, "/// The interface of `glsl/{stem}.comp`, read from its SPIR-V.\npub mod {stem} {{").unwrap();
    match variant {
        None => writeln!(w, "    /// Its SPIR-V.\n    pub const SPIRV: &[u8] = {spirv};").unwrap(),
        Some((enum_name, n)) => writeln!(
            w,
            "    const MODULES: [&[u8]; {n}] = {spirv};\n    /// The SPIR-V of its module for `variant`.\n    pub fn spirv(variant: super::{enum_name}) -> &'static [u8] {{\n        MODULES[variant as usize]\n    }}"
        )
        .unwrap(),
    }
    for (id, name) in &constants {
        writeln!(w, "    /// `{name}`: `layout(constant_id = {id})`.\n    pub const {name}: super::SpecId = super::SpecId({id});").unwrap();
    }
    if !push.is_empty() {
        writeln!(
            w,
            "    /// Its push-constant block as std430 lays it out: one 32-bit scalar a member, packed.\n    #[repr(C)]\n    #[derive(Debug, Clone, Copy, Default, PartialEq)]\n    pub struct Push {{"
        )
        .unwrap();
        for (member, offset, scalar) in push {
            writeln!(w, "        /// `{member}`, at byte {offset}.\n        pub {member}: {},", scalar.rust()).unwrap();
        }
        let words: Vec<String> = push
            .iter()
            .map(|(m, _, s)| match s {
                Scalar::U32 => format!("self.{m}"),
                Scalar::I32 => format!("self.{m} as u32"),
                Scalar::F32 => format!("self.{m}.to_bits()"),
            })
            .collect();
        writeln!(
            w,
            "    }}\n    impl Push {{\n        /// Its size in bytes.\n        pub const BYTES: u32 = {};\n        /// Its members as the words the shader reads (floats as their bits), in order.\n        pub fn words(&self) -> [u32; {}] {{\n            [{}]\n        }}\n    }}\n    const _: () = assert!(std::mem::size_of::<Push>() == Push::BYTES as usize);",
            4 * push.len(),
            push.len(),
            words.join(", ")
        )
        .unwrap();
    }
    writeln!(w, "}}").unwrap();
    out
}

/// The enum of a `variants:` line's values: `READ TEXEL BLOCK` is `Read::{Texel, Block}`.
pub fn variant_enum(macro_name: &str, values: &[String]) -> (String, String) {
    let camel = |s: &str| -> String { s.split('_').map(|p| p[..1].to_uppercase() + &p[1..].to_lowercase()).collect::<String>() };
    let name = camel(macro_name);
    let mut out = format!("/// The modules of a shader compiled once per value of its `{macro_name}` macro.\n#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]\npub enum {name} {{\n");
    for v in values {
        writeln!(out, "    /// `{macro_name} == {macro_name}_{v}`.\n    {},", camel(v)).unwrap();
    }
    out.push_str("}\n");
    (name, out)
}
