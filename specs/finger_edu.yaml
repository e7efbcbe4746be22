# The 3-joint FingerEdu finger from example-robot-data (a real finger, like our seeds).
name: finger_edu
description: "FingerEdu 3-joint finger from example-robot-data."
urdf: example-robot-data://finger_edu_description/robots/finger_edu.urdf
base: base_link
tip: finger_tip_link
