//! What a compiled shader declares, read from its SPIR-V: the layout of its
//! structs (Offset / ArrayStride decorations; tests/layout.rs holds every
//! shared struct to its Rust twin), the resources it binds by name and kind,
//! its push-constant block's size and its workgroup size, from which
//! pipelines build their layouts (`ComputePipeline::new`), so the host never
//! restates a binding slot, a push-constant size or a local size.

use super::conv::BindingKind;
use std::collections::HashMap;

pub const OP_NAME: u32 = 5;
pub const OP_MEMBER_NAME: u32 = 6;
pub const OP_TYPE_INT: u32 = 21;
pub const OP_TYPE_FLOAT: u32 = 22;
pub const OP_TYPE_VECTOR: u32 = 23;
pub const OP_TYPE_ARRAY: u32 = 28;
pub const OP_TYPE_RUNTIME_ARRAY: u32 = 29;
pub const OP_TYPE_STRUCT: u32 = 30;
pub const OP_CONSTANT: u32 = 43;
pub const OP_DECORATE: u32 = 71;
const OP_TYPE_IMAGE: u32 = 25;
const OP_TYPE_SAMPLED_IMAGE: u32 = 27;
const OP_TYPE_POINTER: u32 = 32;
const OP_VARIABLE: u32 = 59;
const OP_EXECUTION_MODE: u32 = 16;
const OP_EXECUTION_MODE_ID: u32 = 331;
const EXECUTION_MODE_LOCAL_SIZE: u32 = 17;
const EXECUTION_MODE_LOCAL_SIZE_ID: u32 = 38;
const STORAGE_PUSH_CONSTANT: u32 = 9;
const DECORATION_BLOCK: u32 = 2;
const DECORATION_BUFFER_BLOCK: u32 = 3;
const DECORATION_BINDING: u32 = 33;
const STORAGE_UNIFORM_CONSTANT: u32 = 0;
const STORAGE_UNIFORM: u32 = 2;
const STORAGE_STORAGE_BUFFER: u32 = 12;
const DIM_BUFFER: u32 = 5;

pub const OP_MEMBER_DECORATE: u32 = 72;
pub const DECORATION_ARRAY_STRIDE: u32 = 6;
pub const DECORATION_OFFSET: u32 = 35;
pub const DECORATION_SPEC_ID: u32 = 1;

/// Just enough of a SPIR-V reader to recover struct layouts and the
/// resources a shader binds.
#[derive(Default)]
pub struct Module {
    pub names: HashMap<u32, String>,
    pub member_names: HashMap<(u32, u32), String>,
    pub member_offsets: HashMap<(u32, u32), u32>,
    pub array_strides: HashMap<u32, u32>,
    pub types: HashMap<u32, Vec<u32>>, // id -> (opcode, operands after the result id)
    pub constants: HashMap<u32, u32>,
    pub spec_ids: HashMap<u32, u32>,
    /// Variable id -> its Binding decoration.
    pub bindings: HashMap<u32, u32>,
    /// Struct id -> Block or BufferBlock.
    pub blocks: HashMap<u32, u32>,
    /// Variable id -> (pointer type id, storage class).
    pub variables: HashMap<u32, (u32, u32)>,
    /// LocalSize's literals, or LocalSizeId's constant ids.
    local_size: Option<[u32; 3]>,
    local_size_ids: Option<[u32; 3]>,
}

fn literal_string(words: &[u32]) -> String {
    let bytes: Vec<u8> = words
        .iter()
        .flat_map(|w| w.to_le_bytes())
        .take_while(|b| *b != 0)
        .collect();
    String::from_utf8(bytes).unwrap()
}

impl Module {
    /// Reads a module; `None` if it is not SPIR-V.
    pub fn parse(bytes: &[u8]) -> Option<Self> {
        let words: Vec<u32> = bytes
            .chunks_exact(4)
            .map(|c| u32::from_le_bytes(c.try_into().unwrap()))
            .collect();
        if words.len() < 5 || words[0] != 0x0723_0203 {
            return None;
        }
        let mut m = Module::default();
        let mut i = 5;
        while i < words.len() {
            let count = (words[i] >> 16) as usize;
            let op = words[i] & 0xffff;
            if count == 0 || i + count > words.len() {
                return None;
            }
            let args = &words[i + 1..i + count];
            match op {
                OP_NAME => {
                    m.names.insert(args[0], literal_string(&args[1..]));
                }
                OP_MEMBER_NAME => {
                    m.member_names
                        .insert((args[0], args[1]), literal_string(&args[2..]));
                }
                OP_MEMBER_DECORATE if args[2] == DECORATION_OFFSET => {
                    m.member_offsets.insert((args[0], args[1]), args[3]);
                }
                OP_DECORATE if args[1] == DECORATION_ARRAY_STRIDE => {
                    m.array_strides.insert(args[0], args[2]);
                }
                OP_DECORATE if args[1] == DECORATION_SPEC_ID => {
                    m.spec_ids.insert(args[0], args[2]);
                }
                OP_TYPE_INT
                | OP_TYPE_FLOAT
                | OP_TYPE_VECTOR
                | OP_TYPE_ARRAY
                | OP_TYPE_RUNTIME_ARRAY
                | OP_TYPE_STRUCT => {
                    let mut t = vec![op];
                    t.extend_from_slice(&args[1..]);
                    m.types.insert(args[0], t);
                }
                OP_CONSTANT => {
                    m.constants.insert(args[1], args[2]);
                }
                OP_DECORATE if args[1] == DECORATION_BINDING => {
                    m.bindings.insert(args[0], args[2]);
                }
                OP_DECORATE
                    if args[1] == DECORATION_BLOCK || args[1] == DECORATION_BUFFER_BLOCK =>
                {
                    m.blocks.insert(args[0], args[1]);
                }
                OP_TYPE_IMAGE | OP_TYPE_SAMPLED_IMAGE | OP_TYPE_POINTER => {
                    let mut t = vec![op];
                    t.extend_from_slice(&args[1..]);
                    m.types.insert(args[0], t);
                }
                OP_VARIABLE => {
                    m.variables.insert(args[1], (args[0], args[2]));
                }
                OP_EXECUTION_MODE if args[1] == EXECUTION_MODE_LOCAL_SIZE => {
                    m.local_size = Some([args[2], args[3], args[4]]);
                }
                OP_EXECUTION_MODE_ID if args[1] == EXECUTION_MODE_LOCAL_SIZE_ID => {
                    m.local_size_ids = Some([args[2], args[3], args[4]]);
                }
                _ => {}
            }
            i += count;
        }
        Some(m)
    }

    /// The explicitly laid-out struct (the one with Offset decorations) named `name`.
    pub fn struct_id(&self, name: &str) -> u32 {
        self.find_struct(name)
            .unwrap_or_else(|| panic!("no laid-out struct {name} in the shader"))
    }

    /// The laid-out struct named `name`, if the shader has one.
    pub fn find_struct(&self, name: &str) -> Option<u32> {
        self.types
            .iter()
            .filter(|(id, t)| {
                t[0] == OP_TYPE_STRUCT && self.names.get(id).is_some_and(|n| n == name)
            })
            .map(|(id, _)| *id)
            .find(|id| self.member_offsets.contains_key(&(*id, 0)))
    }

    pub fn size_of(&self, id: u32) -> u32 {
        let t = &self.types[&id];
        match t[0] {
            OP_TYPE_INT | OP_TYPE_FLOAT => t[1] / 8,
            OP_TYPE_VECTOR => t[2] * self.size_of(t[1]),
            OP_TYPE_ARRAY => self.array_strides[&id] * self.constants[&t[2]],
            OP_TYPE_STRUCT => {
                let members = &t[1..];
                let end = members
                    .iter()
                    .enumerate()
                    .map(|(i, member)| self.member_offsets[&(id, i as u32)] + self.size_of(*member))
                    .max()
                    .unwrap_or(0);
                end.div_ceil(16) * 16
            }
            op => panic!("size of type op {op}"),
        }
    }

    /// The workgroup size (LocalSize, or LocalSizeId's constants, which
    /// glslang emits for SPIR-V 1.6).
    pub fn local_size(&self) -> Option<[u32; 3]> {
        self.local_size.or_else(|| {
            let ids = self.local_size_ids?;
            Some([
                *self.constants.get(&ids[0])?,
                *self.constants.get(&ids[1])?,
                *self.constants.get(&ids[2])?,
            ])
        })
    }

    /// The push-constant blocks' struct ids (a shader has at most one).
    pub fn push_constant_blocks(&self) -> Vec<u32> {
        self.variables
            .values()
            .filter(|(_, storage)| *storage == STORAGE_PUSH_CONSTANT)
            .filter_map(|(pointer, _)| self.types.get(pointer).map(|t| t[2]))
            .collect()
    }

    /// The size of the push-constant block, 0 without one: the last
    /// member's end, as the shader reads it.
    pub fn push_constant_bytes(&self) -> u32 {
        self.push_constant_blocks()
            .into_iter()
            .map(|block| {
                let members = self.types[&block].len() - 1;
                (0..members as u32)
                    .map(|i| {
                        self.member_offsets[&(block, i)]
                            + self.size_of(self.types[&block][1 + i as usize])
                    })
                    .max()
                    .unwrap_or(0)
            })
            .max()
            .unwrap_or(0)
    }

    /// (member name, offset) in declaration order, and the struct's size.
    pub fn layout(&self, name: &str) -> (Vec<(String, u32)>, u32) {
        let id = self.struct_id(name);
        let members = self.types[&id].len() - 1;
        let fields = (0..members as u32)
            .map(|i| {
                (
                    self.member_names[&(id, i)].clone(),
                    self.member_offsets[&(id, i)],
                )
            })
            .collect();
        (fields, self.size_of(id))
    }
}

/// One resource a shader binds (descriptor set 0).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ShaderBinding {
    /// A buffer block's type name (`buffer PhotonMap { … }`: "PhotonMap"),
    /// or the variable's name for images and texel buffers.
    pub name: String,
    pub binding: u32,
    pub kind: BindingKind,
}

impl Module {
    /// Every resource the shader binds, in binding order; an error names a
    /// resource of a kind the pipelines do not bind.
    pub fn shader_bindings(&self) -> Result<Vec<ShaderBinding>, String> {
        let mut out = Vec::new();
        for (&variable, &binding) in &self.bindings {
            let Some(&(pointer, storage)) = self.variables.get(&variable) else {
                continue;
            };
            let pointee = self.types.get(&pointer).map_or(0, |t| t[2]);
            let pointee_type = self.types.get(&pointee).cloned().unwrap_or_default();
            let named = |id: u32| self.names.get(&id).cloned().unwrap_or_default();
            let (kind, name) = match storage {
                STORAGE_UNIFORM if self.blocks.get(&pointee) == Some(&DECORATION_BLOCK) => {
                    (BindingKind::UniformBuffer, named(pointee))
                }
                STORAGE_UNIFORM | STORAGE_STORAGE_BUFFER => {
                    (BindingKind::StorageBuffer, named(pointee))
                }
                STORAGE_UNIFORM_CONSTANT => {
                    let image = match pointee_type.first() {
                        Some(&OP_TYPE_SAMPLED_IMAGE) => self.types.get(&pointee_type[1]),
                        Some(&OP_TYPE_IMAGE) => Some(&pointee_type),
                        _ => None,
                    };
                    // OpTypeImage: op, sampled type, dim, depth, arrayed, ms, sampled.
                    let kind = match image.map(|t| (t[2], t[6], pointee_type[0])) {
                        // A (u)samplerBuffer: glslang emits the image itself.
                        Some((DIM_BUFFER, 1, _)) => BindingKind::UniformTexelBuffer,
                        Some((DIM_BUFFER, 2, OP_TYPE_IMAGE)) => BindingKind::StorageTexelBuffer,
                        Some((dim, 2, OP_TYPE_IMAGE)) if dim != DIM_BUFFER => {
                            BindingKind::StorageImage
                        }
                        _ => {
                            return Err(format!(
                                "binding {binding} (`{}`) is of a kind pipelines do not bind",
                                named(variable)
                            ))
                        }
                    };
                    (kind, named(variable))
                }
                _ => continue,
            };
            out.push(ShaderBinding {
                name,
                binding,
                kind,
            });
        }
        out.sort_by_key(|b| b.binding);
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shaders;

    /// Every shader's resources are of kinds the pipelines bind, each name
    /// once.
    #[test]
    fn every_shader_declares_bindable_resources() {
        for &(name, spirv) in shaders::ALL {
            let module = Module::parse(spirv).unwrap();
            let bindings = module.shader_bindings().unwrap();
            assert!(!bindings.is_empty(), "{name}");
            assert!(module.local_size().is_some(), "{name}: no workgroup size");
            for (i, b) in bindings.iter().enumerate() {
                assert!(
                    !b.name.is_empty(),
                    "{name}: binding {} has no name",
                    b.binding
                );
                assert!(
                    bindings[..i].iter().all(|o| o.name != b.name),
                    "{name}: `{}` twice",
                    b.name
                );
            }
        }
    }
}
