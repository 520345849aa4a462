//! CSG nodes and the trees they form, down to their closed leaves.

use glam::DMat4;
use toml::Spanned;

use super::objects::{describe, object_material, shape_keys, transform_matrix, validate_object};
use super::{object_label, Ctx, Inherited, Materials};
use crate::csg::{leaf_interval_bound, CsgOp, TreeBound};
use crate::error::SceneError;
use crate::scene::format::ObjectDesc;
use crate::scene::transform::check_placement;
use crate::scene::{CsgNode, Object};

/// Checks a CSG node's own keys and children count; returns its children,
/// what they inherit and the node's own material.
pub(super) fn validate_node_keys<'o>(
    ctx: &Ctx,
    label: &str,
    obj: &'o Spanned<ObjectDesc>,
    inherited: &Inherited,
    mats: &mut Materials,
) -> Result<NodeParts<'o>, SceneError> {
    let o = obj.get_ref();
    let type_name = o.kind.get_ref();
    let a = if type_name.starts_with(['a', 'e', 'i', 'o', 'u']) { "an" } else { "a" };
    if let Some((key, span)) = shape_keys(o).into_iter().next() {
        return ctx.err(span, format!("{label}: `{key}` is not a key of a {type_name} (a CSG node)"));
    }
    let children = match &o.children {
        Some(c) if c.get_ref().len() >= 2 => c.get_ref().as_slice(),
        Some(c) => {
            return ctx.err(
                c.span(),
                format!("{label}: {a} {type_name} needs at least two children, not {}", c.get_ref().len()),
            )
        }
        None => {
            return ctx.err(
                obj.span(),
                format!("{label}: {a} {type_name} needs at least two children (`[[object.children]]` tables)"),
            )
        }
    };
    let world_from_node = inherited.world_from_node * transform_matrix(ctx, label, obj, DMat4::IDENTITY)?;
    let own = object_material(ctx, label, o, mats)?;
    let down = Inherited { world_from_node, material: own.unwrap_or(inherited.material), forced: inherited.forced };
    Ok(NodeParts { children, down, own })
}

/// A CSG node's children, what they inherit and its own material.
pub(super) struct NodeParts<'o> {
    pub(super) children: &'o [Spanned<ObjectDesc>],
    pub(super) down: Inherited,
    pub(super) own: Option<u32>,
}

/// Validates a CSG node below the top (or a non-union root) and bounds what
/// it produces along a ray.
pub(super) fn validate_csg(
    ctx: &Ctx,
    label: &str,
    obj: &Spanned<ObjectDesc>,
    inherited: &Inherited,
    mats: &mut Materials,
) -> Result<(CsgNode, TreeBound), SceneError> {
    let o = obj.get_ref();
    if o.kind.get_ref() == "mesh" {
        return ctx.err(o.kind.span(), format!("{label}: a mesh cannot be a CSG operand (use closed solids)"));
    }
    if o.kind.get_ref() == "bicubic_patch" {
        return ctx.err(
            o.kind.span(),
            format!("{label}: a bicubic_patch is an open surface, not a solid, so it cannot be a CSG operand"),
        );
    }
    let Some(op) = CsgOp::from_name(o.kind.get_ref()) else {
        // A leaf: a closed primitive
        let mut object = validate_object(ctx, label, obj, mats, inherited.material)?;
        if !object.shape.is_closed() {
            return ctx.err(
                o.kind.span(),
                format!(
                    "{label}: a {} is an open surface, not a solid, so it cannot be a CSG operand \
                     (use closed solids, planes or quadrics)",
                    o.kind.get_ref()
                ),
            );
        }
        place_leaf(ctx, label, obj, &mut object, inherited)?;
        let bound = TreeBound::leaf(leaf_interval_bound(&object.shape));
        return Ok((CsgNode::Leaf(Box::new(object)), bound));
    };
    let NodeParts { children, mut down, own } = validate_node_keys(ctx, label, obj, inherited, mats)?;
    let mut nodes = Vec::with_capacity(children.len());
    let mut bounds = Vec::with_capacity(children.len());
    for (k, child) in children.iter().enumerate() {
        // The surfaces cut by a difference with a material of its own show it
        if op == CsgOp::Difference && k == 1 && own.is_some() && down.forced.is_none() {
            down.forced = own;
        }
        let child_label = object_label(child.get_ref(), &format!("{label}, child {}", k + 1));
        let (node, bound) = validate_csg(ctx, &child_label, child, &down, mats)?;
        nodes.push(node);
        bounds.push(bound);
    }
    Ok((CsgNode::Node { op, children: nodes }, TreeBound::node(op, &bounds)))
}

/// Composes the placement of the nodes above into a leaf's and applies the
/// material a cutting `difference` forces.
pub(super) fn place_leaf(
    ctx: &Ctx,
    label: &str,
    obj: &Spanned<ObjectDesc>,
    object: &mut Object,
    inherited: &Inherited,
) -> Result<(), SceneError> {
    object.world_from_object = inherited.world_from_node * object.world_from_object;
    if let Err(problem) = check_placement(&object.world_from_object) {
        return ctx.err(obj.span(), format!("{label}: {}", describe(problem)));
    }
    if let Some(m) = inherited.forced {
        object.material = m;
    }
    Ok(())
}
