//! The ROS message types generated from the vendored `.msg` files in `dvrk/msg/`.
#![allow(clippy::all, missing_docs, non_snake_case, non_camel_case_types, unused)]
include!(concat!(env!("OUT_DIR"), "/ros_msgs.rs"));
