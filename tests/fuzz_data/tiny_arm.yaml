# fuzz base: the small URDF arm beside this file (valid, verified).
name: tiny_arm
description: "Fuzz base: a small URDF arm."
urdf: tiny_arm.urdf
base: base_link
tip: tool
