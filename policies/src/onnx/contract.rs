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

/// `[batch, width]` as the contract writes it.
fn wanted(width: usize) -> String {
    format!("[batch, {width}]")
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
    kind: &str,
    v: &ValueInfoProto,
    width: usize,
    required_shape: bool,
) -> Result<(), String> {
    let name = &v.name;
    let Some(t) = tensor_type(v) else {
        return if required_shape {
            Err(format!(
                "{kind} `{name}` declares no tensor type, the contract wants f32 {}",
                wanted(width)
            ))
        } else {
            Ok(())
        };
    };
    if t.elem_type != DataType::Undefined as i32 && t.elem_type != DataType::Float as i32 {
        return Err(format!(
            "{kind} `{name}` has element type {}, the contract wants float (f32)",
            type_name(t.elem_type)
        ));
    }
    let Some(shape) = &t.shape else {
        return if required_shape {
            Err(format!(
                "{kind} `{name}` declares no shape, the contract wants {}",
                wanted(width)
            ))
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
        let text: Vec<String> = dims.iter().map(|d| dim_text(d)).collect();
        Err(format!(
            "{kind} `{name}` has shape [{}], the contract wants {}",
            text.join(", "),
            wanted(width)
        ))
    }
}

fn names(values: &[ValueInfoProto]) -> String {
    if values.is_empty() {
        return "none".into();
    }
    values
        .iter()
        .map(|v| format!("`{}`", v.name))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Checks the graph's declared interface: one input `obs` `[batch, obs_len]`, the role's
/// outputs by name (and declared shape, if any), and that every listed output is produced.
pub fn check_graph(graph: &GraphProto, role: Role, obs_len: usize) -> Result<(), String> {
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
            return Err(format!(
                "input is named `{}`, the contract wants one input `{OBS_INPUT}`",
                other.name
            ))
        }
        _ => {
            return Err(format!(
                "has {} inputs ({}), the contract wants one input `{OBS_INPUT}` {}",
                inputs.len(),
                names(&inputs),
                wanted(obs_len)
            ))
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
        return Err(format!(
            "output `{}` is listed but no node produces it",
            o.name
        ));
    }
    for (name, width) in outputs_for(role) {
        match graph.output.iter().find(|o| o.name == *name) {
            Some(o) => check_declared("output", o, *width, false)?,
            None => {
                let all: Vec<String> = outputs_for(role)
                    .iter()
                    .map(|(n, w)| format!("`{n}` {}", wanted(*w)))
                    .collect();
                return Err(format!(
                    "output `{name}` is missing (the model has outputs {}); role `{role}` wants {}",
                    names(&graph.output),
                    all.join(" and ")
                ));
            }
        }
    }
    Ok(())
}

/// Checks the shapes tract inferred for a batch of one: each output is f32 `[1, width]`.
/// The model's outputs must be the role's, in [`outputs_for`] order.
pub fn check_typed(model: &TypedModel, role: Role) -> Result<(), String> {
    for (ix, (name, width)) in outputs_for(role).iter().enumerate() {
        let fact = model
            .output_fact(ix)
            .map_err(|e| format!("output `{name}`: {e:#}"))?;
        let dims: Vec<String> = fact.shape.iter().map(|d| d.to_string()).collect();
        if fact.shape.as_concrete() != Some(&[1, *width][..]) {
            return Err(format!(
                "output `{name}` has shape [{}], the contract wants {}",
                dims.join(", "),
                wanted(*width)
            ));
        }
        if fact.datum_type != DatumType::F32 {
            return Err(format!(
                "output `{name}` has element type {:?}, the contract wants f32",
                fact.datum_type
            ));
        }
    }
    Ok(())
}
