//! An engine-neutral, shared multi-root BDD DAG: the exchange format between engines, the
//! controller JSON and the code generators (one 2:1 mux per node).

use super::Var;
use serde::{Deserialize, Serialize};

/// A reference to a DAG node or a terminal.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum NodeRef {
    /// The constant false.
    False,
    /// The constant true.
    True,
    /// The node at this index of [`Dag::nodes`].
    Node(u32),
}

/// One decision node: `if var then hi else lo`.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct DagNode {
    /// The decision variable.
    pub var: Var,
    /// The child when `var` is false.
    pub lo: NodeRef,
    /// The child when `var` is true.
    pub hi: NodeRef,
}

/// Shared, reduced, ordered nodes of several functions. Children always come before their
/// parents, so a single forward pass evaluates every node.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Dag {
    /// Nodes, children first.
    pub nodes: Vec<DagNode>,
    /// One root per exported function.
    pub roots: Vec<NodeRef>,
}

impl Dag {
    /// Evaluate one root under a full assignment indexed by variable.
    pub fn eval(&self, root: NodeRef, assignment: &[bool]) -> bool {
        let mut cur = root;
        loop {
            match cur {
                NodeRef::False => return false,
                NodeRef::True => return true,
                NodeRef::Node(i) => {
                    let n = &self.nodes[i as usize];
                    cur = if assignment[n.var.index()] {
                        n.hi
                    } else {
                        n.lo
                    };
                }
            }
        }
    }

    /// Number of decision nodes.
    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    /// True when there are no decision nodes.
    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }
}
