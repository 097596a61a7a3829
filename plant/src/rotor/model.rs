//! Assembly of the finite-element rotor: shaft elements, rigid discs, ball bearings, damping.
//!
//! Global DOFs are `[u, v, θ, ψ]` per node (docs/model.md). Pinned nodes (u = v = 0) are
//! eliminated; every matrix of [`RotorModel`] is over the remaining, "free" DOFs.

use nalgebra::DMatrix;

use super::shaft::{self, ShaftSection};
use crate::linalg::{generalized_symmetric_eigen, select};

/// Local DOF offsets within a node.
pub mod dof {
    /// x translation u [m].
    pub const U: usize = 0;
    /// y translation v [m].
    pub const V: usize = 1;
    /// Rotation about x, θ = −∂v/∂z [rad].
    pub const THETA: usize = 2;
    /// Rotation about y, ψ = +∂u/∂z [rad].
    pub const PSI: usize = 3;
}

/// A rigid disc sitting on a shaft node.
#[derive(Debug, Clone, PartialEq)]
pub struct Disc {
    /// Name used by the scenario ("mb", "big", "aux").
    pub name: String,
    /// Node index (0 at z = 0).
    pub node: usize,
    /// Mass m [kg].
    pub mass: f64,
    /// Diametral moment of inertia I_d [kg m²].
    pub diametral_inertia: f64,
    /// Polar moment of inertia I_p [kg m²].
    pub polar_inertia: f64,
    /// Outer radius [m] (the contact radius R of the aux disc).
    pub radius: f64,
}

/// An isotropic ball bearing modelled as spring–damper on u and v of a node.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bearing {
    /// Node index.
    pub node: usize,
    /// Stiffness k_b [N/m].
    pub stiffness: f64,
    /// Damping c_b [N s/m].
    pub damping: f64,
}

/// Structural damping of the rotor, added to the bearings' dampers.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum RotorDamping {
    /// ζ on every undamped mode of the non-spinning rotor on its bearing springs:
    /// C = M Φ diag(2ζω) Φᵀ M.
    Modal {
        /// Modal damping ratio ζ of every mode [-].
        ratio: f64,
    },
    /// C = α M + β K.
    Rayleigh {
        /// Mass-proportional coefficient α [1/s].
        alpha: f64,
        /// Stiffness-proportional coefficient β [s].
        beta: f64,
    },
}

/// Everything needed to assemble a rotor.
#[derive(Debug, Clone, PartialEq)]
pub struct RotorDefinition {
    /// Shaft cross-section and material.
    pub section: ShaftSection,
    /// Shaft length L [m], from z = 0.
    pub length: f64,
    /// Number of equal elements.
    pub elements: usize,
    /// Include the shaft's rotary inertia (Rayleigh beam).
    pub rotary_inertia: bool,
    /// Include the shaft's gyroscopic matrix.
    pub shaft_gyroscopics: bool,
    /// Rigid discs.
    pub discs: Vec<Disc>,
    /// Ball bearings.
    pub bearings: Vec<Bearing>,
    /// Nodes whose translations are held at zero (simple supports; a pinned aux node).
    pub pinned_nodes: Vec<usize>,
    /// Structural damping.
    pub damping: RotorDamping,
}

/// Why a rotor cannot be assembled.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RotorError {
    /// A disc, bearing or pinned node lies beyond the shaft's last node.
    #[error("node {node} of `{what}` is outside the shaft's nodes 0..={last}")]
    NodeOutOfRange {
        /// What names the node: `disc NAME`, `bearing` or `pinned node`.
        what: String,
        /// The node index given.
        node: usize,
        /// Index of the shaft's last node (its number of elements).
        last: usize,
    },
    /// The mass matrix M is not positive definite, so the undamped modes for modal damping do not exist.
    #[error("the rotor's mass matrix is not positive definite")]
    MassNotDefinite,
    /// Modal damping with ζ > 0 was asked of a rotor with a rigid-body mode (lowest ω² ≤ 0).
    #[error("modal damping needs a rotor without rigid-body modes (add bearings or supports); lowest ω² = {lowest}")]
    RigidBodyMode {
        /// Lowest eigenvalue ω² of (K, M) [rad²/s²].
        lowest: f64,
    },
}

/// The assembled rotor over its free DOFs: M q̈ + (C + Ω G) q̇ + K q = f.
#[derive(Debug, Clone)]
pub struct RotorModel {
    /// The definition it was built from.
    pub definition: RotorDefinition,
    /// Mass matrix M [kg, kg m, kg m²].
    pub mass: DMatrix<f64>,
    /// Stiffness matrix K (shaft and bearings).
    pub stiffness: DMatrix<f64>,
    /// Damping matrix C (bearings and structural).
    pub damping: DMatrix<f64>,
    /// Gyroscopic matrix G per unit spin (skew); the speed-dependent term is Ω G.
    pub gyroscopic: DMatrix<f64>,
    /// Global DOF index (4·node + local) of each free DOF.
    pub free_dofs: Vec<usize>,
    /// Free DOF index of each global DOF (`None` if eliminated).
    pub global_to_free: Vec<Option<usize>>,
}

impl RotorDefinition {
    /// Element length L/n [m].
    pub fn element_length(&self) -> f64 {
        self.length / self.elements as f64
    }

    /// Number of nodes n + 1.
    pub fn nodes(&self) -> usize {
        self.elements + 1
    }

    /// Axial position of a node [m].
    pub fn node_z(&self, node: usize) -> f64 {
        node as f64 * self.element_length()
    }

    /// The disc with this name.
    pub fn disc(&self, name: &str) -> Option<&Disc> {
        self.discs.iter().find(|d| d.name == name)
    }

    fn check_nodes(&self) -> Result<(), RotorError> {
        let last = self.elements;
        let check = |what: String, node: usize| {
            if node > last {
                Err(RotorError::NodeOutOfRange { what, node, last })
            } else {
                Ok(())
            }
        };
        for d in &self.discs {
            check(format!("disc {}", d.name), d.node)?;
        }
        for b in &self.bearings {
            check("bearing".into(), b.node)?;
        }
        for &p in &self.pinned_nodes {
            check("pinned node".into(), p)?;
        }
        Ok(())
    }

    /// Assembles the global matrices and eliminates pinned translations.
    pub fn assemble(&self) -> Result<RotorModel, RotorError> {
        self.check_nodes()?;
        let n = 4 * self.nodes();
        let l = self.element_length();
        let s = &self.section;
        let mut m = DMatrix::zeros(n, n);
        let mut k = DMatrix::zeros(n, n);
        let mut g = DMatrix::zeros(n, n);
        let mut c = DMatrix::zeros(n, n);
        let k_e = shaft::stiffness(s, l);
        let mut m_e = shaft::translational_mass(s, l);
        if self.rotary_inertia {
            m_e += shaft::rotary_mass(s, l);
        }
        let g_e = shaft::gyroscopic(s, l);
        for e in 0..self.elements {
            let at = 4 * e;
            for i in 0..8 {
                for j in 0..8 {
                    m[(at + i, at + j)] += m_e[(i, j)];
                    k[(at + i, at + j)] += k_e[(i, j)];
                    if self.shaft_gyroscopics {
                        g[(at + i, at + j)] += g_e[(i, j)];
                    }
                }
            }
        }
        for d in &self.discs {
            let at = 4 * d.node;
            m[(at + dof::U, at + dof::U)] += d.mass;
            m[(at + dof::V, at + dof::V)] += d.mass;
            m[(at + dof::THETA, at + dof::THETA)] += d.diametral_inertia;
            m[(at + dof::PSI, at + dof::PSI)] += d.diametral_inertia;
            g[(at + dof::THETA, at + dof::PSI)] += d.polar_inertia;
            g[(at + dof::PSI, at + dof::THETA)] -= d.polar_inertia;
        }
        for b in &self.bearings {
            let at = 4 * b.node;
            for local in [dof::U, dof::V] {
                k[(at + local, at + local)] += b.stiffness;
                c[(at + local, at + local)] += b.damping;
            }
        }
        let pinned = |global: usize| {
            let local = global % 4;
            (local == dof::U || local == dof::V) && self.pinned_nodes.contains(&(global / 4))
        };
        let free_dofs: Vec<usize> = (0..n).filter(|&i| !pinned(i)).collect();
        let mut global_to_free = vec![None; n];
        for (f, &gdof) in free_dofs.iter().enumerate() {
            global_to_free[gdof] = Some(f);
        }
        let mass = select(&m, &free_dofs, &free_dofs);
        let stiffness = select(&k, &free_dofs, &free_dofs);
        let gyroscopic = select(&g, &free_dofs, &free_dofs);
        let mut damping = select(&c, &free_dofs, &free_dofs);
        damping += structural_damping(self.damping, &mass, &stiffness)?;
        Ok(RotorModel { definition: self.clone(), mass, stiffness, damping, gyroscopic, free_dofs, global_to_free })
    }
}

fn structural_damping(
    damping: RotorDamping,
    mass: &DMatrix<f64>,
    stiffness: &DMatrix<f64>,
) -> Result<DMatrix<f64>, RotorError> {
    match damping {
        RotorDamping::Rayleigh { alpha, beta } => Ok(mass * alpha + stiffness * beta),
        RotorDamping::Modal { ratio } => {
            let eig = generalized_symmetric_eigen(stiffness, mass).ok_or(RotorError::MassNotDefinite)?;
            let lowest = eig.eigenvalues[0];
            if ratio > 0.0 && lowest <= 0.0 {
                return Err(RotorError::RigidBodyMode { lowest });
            }
            let m_phi = mass * &eig.vectors;
            let mut scaled = m_phi.clone();
            for (j, &w2) in eig.eigenvalues.iter().enumerate() {
                let factor = 2.0 * ratio * w2.max(0.0).sqrt();
                scaled.column_mut(j).scale_mut(factor);
            }
            let c = &scaled * m_phi.transpose();
            Ok((&c + c.transpose()) * 0.5)
        }
    }
}

impl RotorModel {
    /// This rotor with the translations of `nodes` held at zero: its M, C, G and K restricted to
    /// the other DOFs. The damping stays the free rotor's, as a ring that holds the aux node does
    /// not re-damp the rotor (assembling a definition with the nodes pinned would put the modal
    /// damping on the held rotor's own modes instead).
    pub fn with_nodes_held(&self, nodes: &[usize]) -> RotorModel {
        let held = |free: &usize| {
            let global = self.free_dofs[*free];
            let local = global % 4;
            (local == dof::U || local == dof::V) && nodes.contains(&(global / 4))
        };
        let keep: Vec<usize> = (0..self.dofs()).filter(|f| !held(f)).collect();
        let free_dofs: Vec<usize> = keep.iter().map(|&f| self.free_dofs[f]).collect();
        let mut global_to_free = vec![None; self.global_to_free.len()];
        for (f, &g) in free_dofs.iter().enumerate() {
            global_to_free[g] = Some(f);
        }
        let mut definition = self.definition.clone();
        definition.pinned_nodes.extend(nodes.iter().copied().filter(|n| !self.definition.pinned_nodes.contains(n)));
        RotorModel {
            definition,
            mass: select(&self.mass, &keep, &keep),
            stiffness: select(&self.stiffness, &keep, &keep),
            damping: select(&self.damping, &keep, &keep),
            gyroscopic: select(&self.gyroscopic, &keep, &keep),
            free_dofs,
            global_to_free,
        }
    }

    /// Number of free DOFs.
    pub fn dofs(&self) -> usize {
        self.free_dofs.len()
    }

    /// Free index of a node's local DOF, `None` if pinned.
    pub fn free_index(&self, node: usize, local: usize) -> Option<usize> {
        self.global_to_free.get(4 * node + local).copied().flatten()
    }
}
