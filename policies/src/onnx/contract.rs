//! The model contract of `policies/ONNX.md`, checked before a model runs: first on the graph's
//! declared interface, then on the shapes tract infers for a batch of one.

use std::collections::HashSet;

use tract_onnx::pb::tensor_proto::DataType;
use tract_onnx::pb::tensor_shape_proto::dimension::Value as DimValue;
use tract_onnx::pb::{type_proto, GraphProto, ValueInfoProto};
use tract_onnx::prelude::{DatumType, TypedModel};

use super::card::Role;
use crate::skill::Skill;
use pirate_sim::robot::NUM_ACTUATORS;

/// Name of the one input: the raw observation, f32 `[batch, obs_len]`.
pub const OBS_INPUT: &str = "obs";
/// Continuous policies' Gaussian mean, f32 `[batch, 12]`.
pub const MEAN_OUTPUT: &str = "mean";
/// Continuous policies' Gaussian log standard deviation, f32 `[batch, 12]`.
pub const LOG_STD_OUTPUT: &str = "log_std";
/// The master's skill logits, f32 `[batch, 3]` in [`Skill::ALL`] order.
pub const LOGITS_OUTPUT: &str = "logits";
/// Width of an action output.
pub const ACTION_LEN: usize = NUM_ACTUATORS;
/// Width of the master's logits.
pub const NUM_SKILLS: usize = Skill::ALL.len();

/// The outputs a role must have, as (name, width), in the order the model yields them.
pub fn outputs_for(role: Role) -> &'static [(&'static str, usize)] {
    match role {
        Role::Flat | Role::Skill => &[(MEAN_OUTPUT, ACTION_LEN), (LOG_STD_OUTPUT, ACTION_LEN)],
        Role::Master => &[(LOGITS_OUTPUT, NUM_SKILLS)],
    }
}

/// How a model's graph breaks the contract; each message names the input or output and what
/// the contract wants.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ContractError {
    /// An input or output declares no tensor type.
    #[error("{kind} `{name}` declares no tensor type, the contract wants f32 [batch, {width}]")]
    NoTensorType {
        /// `input` or `output`.
        kind: &'static str,
        /// Its name.
        name: String,
        /// The width the contract wants.
        width: usize,
    },
    /// A declared element type is not f32.
    #[error("{kind} `{name}` has element type {elem_type}, the contract wants float (f32)")]
    ElementType {
        /// `input` or `output`.
        kind: &'static str,
        /// Its name.
        name: String,
        /// The declared type's name.
        elem_type: String,
    },
    /// An input declares no shape.
    #[error("{kind} `{name}` declares no shape, the contract wants [batch, {width}]")]
    NoShape {
        /// `input` or `output`.
        kind: &'static str,
        /// Its name.
        name: String,
        /// The width the contract wants.
        width: usize,
    },
    /// A declared or inferred shape is not `[batch, width]`.
    #[error(
        "{kind} `{name}` has shape [{}], the contract wants [batch, {width}]",
        dims.join(", ")
    )]
    Shape {
        /// `input` or `output`.
        kind: &'static str,
        /// Its name.
        name: String,
        /// The dimensions it has (numbers, symbols or `?`).
        dims: Vec<String>,
        /// The width the contract wants.
        width: usize,
    },
    /// The one input is not called `obs`.
    #[error("input is named `{name}`, the contract wants one input `{OBS_INPUT}`")]
    InputName {
        /// The input's name.
        name: String,
    },
    /// The graph has no input or several.
    #[error(
        "has {} inputs ({}), the contract wants one input `{OBS_INPUT}` [batch, {width}]",
        inputs.len(),
        listed(inputs)
    )]
    InputCount {
        /// The inputs' names.
        inputs: Vec<String>,
        /// The observation length the card gives.
        width: usize,
    },
    /// A listed output is produced by nothing.
    #[error("output `{name}` is listed but no node produces it")]
    Unproduced {
        /// The output's name.
        name: String,
    },
    /// An output the role needs is not among the graph's outputs.
    #[error(
        "output `{name}` is missing (the model has outputs {}); role `{role}` wants {}",
        listed(outputs),
        role_outputs(*role)
    )]
    MissingOutput {
        /// The output the role needs.
        name: &'static str,
        /// The outputs the graph has.
        outputs: Vec<String>,
        /// The card's role.
        role: Role,
    },
    /// The graph reads values that no node, initialiser or input produces.
    #[error("the graph reads values nothing produces: {}", names.join(", "))]
    Unresolved {
        /// The unresolved value names.
        names: Vec<String>,
    },
    /// tract's parsed graph has no outlet of that name.
    #[error("output `{name}` is missing")]
    NoOutlet {
        /// The output the role needs.
        name: &'static str,
    },
    /// tract could not tell an output's type.
    #[error("output `{name}`: {message}")]
    OutputFact {
        /// The output's name.
        name: &'static str,
        /// tract's reason.
        message: String,
    },
    /// An inferred output is not f32.
    #[error("output `{name}` has element type {datum_type:?}, the contract wants f32")]
    InferredType {
        /// The output's name.
        name: &'static str,
        /// The type tract inferred.
        datum_type: DatumType,
    },
}

/// A role's outputs as the contract writes them: `` `mean` [batch, 12] and … ``.
fn role_outputs(role: Role) -> String {
    outputs_for(role)
        .iter()
        .map(|(n, w)| format!("`{n}` [batch, {w}]"))
        .collect::<Vec<_>>()
        .join(" and ")
}

/// A declared dimension: a number, a symbol, or `?` when left open.
fn dim_text(d: &Option<DimValue>) -> String {
    match d {
        Some(DimValue::DimValue(v)) => v.to_string(),
        Some(DimValue::DimParam(p)) if !p.is_empty() => p.clone(),
        _ => "?".into(),
    }
}

/// The declared tensor type of a graph input or output, if any.
fn tensor_type(v: &ValueInfoProto) -> Option<&type_proto::Tensor> {
    match v.r#type.as_ref()?.value.as_ref()? {
        type_proto::Value::TensorType(t) => Some(t),
    }
}

fn type_name(elem_type: i32) -> String {
    DataType::try_from(elem_type)
        .map(|d| d.as_str_name().to_lowercase())
        .unwrap_or_else(|_| format!("type {elem_type}"))
}

/// Checks a declared `[batch, width]` value: f32 if typed, rank 2, width fixed, batch 1 or open.
/// `required_shape` says whether a missing shape is an error (inputs) or fine (outputs).
fn check_declared(
    kind: &'static str,
    v: &ValueInfoProto,
    width: usize,
    required_shape: bool,
) -> Result<(), ContractError> {
    let name = || v.name.clone();
    let Some(t) = tensor_type(v) else {
        return if required_shape {
            Err(ContractError::NoTensorType {
                kind,
                name: name(),
                width,
            })
        } else {
            Ok(())
        };
    };
    if t.elem_type != DataType::Undefined as i32 && t.elem_type != DataType::Float as i32 {
        return Err(ContractError::ElementType {
            kind,
            name: name(),
            elem_type: type_name(t.elem_type),
        });
    }
    let Some(shape) = &t.shape else {
        return if required_shape {
            Err(ContractError::NoShape {
                kind,
                name: name(),
                width,
            })
        } else {
            Ok(())
        };
    };
    let dims: Vec<&Option<DimValue>> = shape.dim.iter().map(|d| &d.value).collect();
    let batch_ok = |d: &Option<DimValue>| !matches!(d, Some(DimValue::DimValue(v)) if *v != 1);
    let ok = dims.len() == 2
        && batch_ok(dims[0])
        && matches!(dims[1], Some(DimValue::DimValue(v)) if *v == width as i64);
    if ok {
        Ok(())
    } else {
        Err(ContractError::Shape {
            kind,
            name: name(),
            dims: dims.iter().map(|d| dim_text(d)).collect(),
            width,
        })
    }
}

/// Backticked names joined by commas, or `none`.
fn listed(names: &[String]) -> String {
    if names.is_empty() {
        return "none".into();
    }
    names
        .iter()
        .map(|n| format!("`{n}`"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The names of graph values.
fn names(values: &[ValueInfoProto]) -> Vec<String> {
    values.iter().map(|v| v.name.clone()).collect()
}

/// Checks the graph's declared interface: one input `obs` `[batch, obs_len]`, the role's
/// outputs by name (and declared shape, if any), and that every listed output is produced.
pub fn check_graph(graph: &GraphProto, role: Role, obs_len: usize) -> Result<(), ContractError> {
    let initialisers: HashSet<&str> = graph.initializer.iter().map(|t| t.name.as_str()).collect();
    let inputs: Vec<ValueInfoProto> = graph
        .input
        .iter()
        .filter(|i| !initialisers.contains(i.name.as_str()))
        .cloned()
        .collect();
    match inputs.as_slice() {
        [obs] if obs.name == OBS_INPUT => check_declared("input", obs, obs_len, true)?,
        [other] => {
            return Err(ContractError::InputName {
                name: other.name.clone(),
            })
        }
        _ => {
            return Err(ContractError::InputCount {
                inputs: names(&inputs),
                width: obs_len,
            })
        }
    }
    let produced: HashSet<&str> = graph
        .node
        .iter()
        .flat_map(|n| n.output.iter().map(String::as_str))
        .chain(initialisers.iter().copied())
        .chain(graph.input.iter().map(|i| i.name.as_str()))
        .collect();
    if let Some(o) = graph
        .output
        .iter()
        .find(|o| !produced.contains(o.name.as_str()))
    {
        return Err(ContractError::Unproduced {
            name: o.name.clone(),
        });
    }
    for (name, width) in outputs_for(role) {
        match graph.output.iter().find(|o| o.name == *name) {
            Some(o) => check_declared("output", o, *width, false)?,
            None => {
                return Err(ContractError::MissingOutput {
                    name,
                    outputs: names(&graph.output),
                    role,
                })
            }
        }
    }
    Ok(())
}

/// Checks the shapes tract inferred for a batch of one: each output is f32 `[1, width]`.
/// The model's outputs must be the role's, in [`outputs_for`] order.
pub fn check_typed(model: &TypedModel, role: Role) -> Result<(), ContractError> {
    for (ix, (name, width)) in outputs_for(role).iter().enumerate() {
        let fact = model
            .output_fact(ix)
            .map_err(|e| ContractError::OutputFact {
                name,
                message: format!("{e:#}"),
            })?;
        if fact.shape.as_concrete() != Some(&[1, *width][..]) {
            return Err(ContractError::Shape {
                kind: "output",
                name: name.to_string(),
                dims: fact.shape.iter().map(|d| d.to_string()).collect(),
                width: *width,
            });
        }
        if fact.datum_type != DatumType::F32 {
            return Err(ContractError::InferredType {
                name,
                datum_type: fact.datum_type,
            });
        }
    }
    Ok(())
}
