//! What the tick loop steps: the [`Physics`] trait, and [`PlantPhysics`], the plant with the
//! commands of the PlantCommand message applied on the physics thread.
//!
//! Owns the boundary types that cross the mailboxes: [`PlantInputs`] (what the I/O side
//! decoded: drive, brake pressure, the latest command) and [`PlantReport`] (what the I/O side
//! encodes). It must not know of CAN, codecs, clocks or mailboxes: the binding fills
//! [`PlantInputs`] from frames and reads [`PlantReport`]; `rt::schedule` calls [`Physics::step`].

use crate::plant::{Inputs, Outputs, Plant, VehicleParams};

/// Something stepped once per tick with the latest input.
pub trait Physics: Send {
    /// What the I/O side writes (a fixed-size `Copy` value).
    type Input: Copy + Send + 'static;
    /// What the I/O side reads after each tick.
    type Output: Copy + Send + 'static;

    /// Advances by `dt` [s] with `input` held over the step.
    fn step(&mut self, input: &Self::Input, dt: f64);

    /// The output after the last step.
    fn output(&self) -> Self::Output;
}

/// An operator command (the PlantCommand message).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum Command {
    /// Nothing to do.
    #[default]
    None,
    /// Back to the start: at rest on the slope, brakes holding (SPEC section 4).
    Reset,
    /// Stop advancing plant time; outputs hold.
    Pause,
    /// Advance again after [`Command::Pause`].
    Resume,
    /// Restart at rest on a slope of this many degrees (the plant's initial state depends on
    /// the slope, so a new slope is a reset with the new `alpha`).
    SetSlope(f64),
}

/// Inputs to the plant as the I/O side decoded them.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PlantInputs {
    /// Drive and brake pressure, held over each step.
    pub inputs: Inputs,
    /// The latest command.
    pub command: Command,
    /// Incremented by the I/O side for every command received; a command is carried out once,
    /// when this changes (the mailbox keeps only the latest value, so of two commands inside
    /// one tick only the second is carried out).
    pub command_seq: u32,
}

/// What the physics thread publishes after each step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlantReport {
    /// The plant's outputs.
    pub outputs: Outputs,
    /// True while paused.
    pub paused: bool,
    /// Commands carried out.
    pub commands_applied: u32,
    /// Commands refused (a slope the plant's parameters reject).
    pub commands_refused: u32,
}

/// The plant, stepped by the tick loop, carrying out commands.
#[derive(Debug, Clone)]
pub struct PlantPhysics {
    plant: Plant,
    params: VehicleParams,
    paused: bool,
    last_command_seq: u32,
    applied: u32,
    refused: u32,
}

impl PlantPhysics {
    /// Wraps a plant; [`Command::Reset`] restarts it from `plant.params()`.
    pub fn new(plant: Plant) -> Self {
        PlantPhysics {
            params: plant.params().clone(),
            plant,
            paused: false,
            last_command_seq: 0,
            applied: 0,
            refused: 0,
        }
    }

    /// The plant.
    pub fn plant(&self) -> &Plant {
        &self.plant
    }

    fn apply(&mut self, command: Command) {
        let restarted = match command {
            Command::None => return,
            Command::Pause => {
                self.paused = true;
                None
            }
            Command::Resume => {
                self.paused = false;
                None
            }
            Command::Reset => Some(Plant::new(self.params.clone())),
            Command::SetSlope(deg) => {
                let mut p = self.params.clone();
                p.alpha_deg = deg;
                Some(Plant::new(p))
            }
        };
        match restarted {
            None => self.applied += 1,
            Some(Ok(plant)) => {
                self.params = plant.params().clone();
                self.plant = plant;
                self.applied += 1;
            }
            Some(Err(_)) => self.refused += 1,
        }
    }
}

impl Physics for PlantPhysics {
    type Input = PlantInputs;
    type Output = PlantReport;

    fn step(&mut self, input: &PlantInputs, dt: f64) {
        if input.command_seq != self.last_command_seq {
            self.last_command_seq = input.command_seq;
            self.apply(input.command);
        }
        if !self.paused {
            self.plant.step(&input.inputs, dt);
        }
    }

    fn output(&self) -> PlantReport {
        PlantReport {
            outputs: *self.plant.outputs(),
            paused: self.paused,
            commands_applied: self.applied,
            commands_refused: self.refused,
        }
    }
}
