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

    /// The nodes reachable from `root` marked in `seen` (children come before parents).
    fn mark(&self, root: NodeRef, seen: &mut [bool]) {
        let mut stack = vec![root];
        while let Some(r) = stack.pop() {
            let NodeRef::Node(i) = r else { continue };
            match seen.get_mut(i as usize) {
                Some(s) if !*s => *s = true,
                _ => continue,
            }
            if let Some(n) = self.nodes.get(i as usize) {
                stack.push(n.lo);
                stack.push(n.hi);
            }
        }
    }

    /// The non-constant roots split into independent parts: roots whose diagrams test a
    /// common variable are in one part. Each part has its own DAG (its reachable nodes,
    /// renumbered in order, one root per member). Parts come in order of their first root;
    /// constant roots are in none. None when a link points past the nodes (a malformed DAG).
    ///
    /// ```
    /// use synth::{Dag, DagNode, NodeRef, Var};
    /// let node = |v, lo, hi| DagNode { var: Var(v), lo, hi };
    /// // Roots: x0, x1 ∧ x2, constant true, x1.
    /// let dag = Dag {
    ///     nodes: vec![
    ///         node(0, NodeRef::False, NodeRef::True),
    ///         node(2, NodeRef::False, NodeRef::True),
    ///         node(1, NodeRef::False, NodeRef::Node(1)),
    ///         node(1, NodeRef::False, NodeRef::True),
    ///     ],
    ///     roots: vec![NodeRef::Node(0), NodeRef::Node(2), NodeRef::True, NodeRef::Node(3)],
    /// };
    /// let parts = dag.independent_parts().unwrap();
    /// let members: Vec<Vec<usize>> = parts.iter().map(|p| p.members.clone()).collect();
    /// assert_eq!(members, vec![vec![0], vec![1, 3]]);
    /// assert_eq!(parts[1].dag.nodes.len(), 3);
    /// ```
    pub fn independent_parts(&self) -> Option<Vec<DagPart>> {
        let n = self.roots.len();
        let mut parent: Vec<usize> = (0..n).collect();
        let find = |parent: &mut [usize], mut x: usize| {
            while let Some(&p) = parent.get(x) {
                if p == x {
                    break;
                }
                let gp = parent.get(p).copied().unwrap_or(p);
                if let Some(slot) = parent.get_mut(x) {
                    *slot = gp;
                }
                x = p;
            }
            x
        };
        let mut owner: std::collections::HashMap<Var, usize> = std::collections::HashMap::new();
        let mut live = Vec::new();
        for (i, r) in self.roots.iter().enumerate() {
            if let NodeRef::Node(_) = r {
                live.push(i);
                let mut seen = vec![false; self.nodes.len()];
                self.mark(*r, &mut seen);
                for (node, _) in self.nodes.iter().zip(&seen).filter(|(_, s)| **s) {
                    let o = *owner.entry(node.var).or_insert(i);
                    let (a, b) = (find(&mut parent, o), find(&mut parent, i));
                    if let Some(slot) = parent.get_mut(a.max(b)) {
                        *slot = a.min(b);
                    }
                }
            }
        }
        let mut groups: Vec<(usize, Vec<usize>)> = Vec::new();
        for i in live {
            let g = find(&mut parent, i);
            match groups.iter_mut().find(|(r, _)| *r == g) {
                Some((_, v)) => v.push(i),
                None => groups.push((g, vec![i])),
            }
        }
        let mut parts = Vec::with_capacity(groups.len());
        for (_, members) in groups {
            let mut seen = vec![false; self.nodes.len()];
            for i in &members {
                self.mark(*self.roots.get(*i)?, &mut seen);
            }
            let mut index = vec![u32::MAX; self.nodes.len()];
            let mut dag = Dag::default();
            let map = |r: NodeRef, index: &[u32]| match r {
                NodeRef::Node(i) => index
                    .get(i as usize)
                    .copied()
                    .filter(|x| *x != u32::MAX)
                    .map(NodeRef::Node),
                c => Some(c),
            };
            for (i, node) in self.nodes.iter().enumerate() {
                if seen.get(i).copied().unwrap_or(false) {
                    dag.nodes.push(DagNode {
                        var: node.var,
                        lo: map(node.lo, &index)?,
                        hi: map(node.hi, &index)?,
                    });
                    if let Some(slot) = index.get_mut(i) {
                        *slot = dag.nodes.len() as u32 - 1;
                    }
                }
            }
            for i in &members {
                dag.roots.push(map(*self.roots.get(*i)?, &index)?);
            }
            parts.push(DagPart { members, dag });
        }
        Some(parts)
    }
}

/// One part of [`Dag::independent_parts`].
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct DagPart {
    /// Indices of its roots in the split DAG's [`Dag::roots`], ascending.
    pub members: Vec<usize>,
    /// Its own DAG: root `j` is the split DAG's root `members[j]`.
    pub dag: Dag,
}
