//! `mechlab eval` — placeholder until the kinematics work lands.
