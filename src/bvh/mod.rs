//! Bounding volume hierarchies: a binned-SAH builder and the flattened node
//! layout both renderers traverse.
