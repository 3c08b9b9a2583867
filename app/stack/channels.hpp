#pragma once
// Every channel between the tasks of the wired stack (app/stack/stack.cpp binds the tasks that
// read and write them; app/tasks/ holds the task adapters that live in files of their own).
#include "common/let_channel.hpp"
#include "common/msg/messages.hpp"

namespace quadpips::app {

struct Channels {
  LetChannel<msg::SensorSnapshot> snapshot;
  LetChannel<msg::GroundTruth> ground_truth;
  LetChannel<msg::BaseState> base_state;
  LetChannel<msg::SafetyStatus> safety;
  LetChannel<msg::JointCommand> safe_command;
  LetChannel<msg::JointCommand> joint_command;
  LetChannel<msg::DepthFrame> depth_frame;
  LetChannel<msg::DepthHealth> depth_health;
  LetChannel<msg::EgocanFloor> egocan_floor;
  LetChannel<msg::StepLabels> step_labels;  // refs into the steppability task's StepLabelFrame pool
  LetChannel<msg::PlanarRegions> planar_regions;
  LetChannel<msg::GoalCommand> goal;
  LetChannel<msg::TorsoPath> torso_path;
  LetChannel<msg::FootholdPlan> foothold_plan;
  LetChannel<msg::PlanarRegions> plan_regions;  // the regions foothold_plan was made on (its ids)
  LetChannel<msg::ReferenceTrajectory> reference;
  LetChannel<msg::ReplanRequest> replan;
  LetChannel<msg::MpcSolution> mpc_solution;
  LetChannel<msg::ControlStatus> control_status;
};

}  // namespace quadpips::app
