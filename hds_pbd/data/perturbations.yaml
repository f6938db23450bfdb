# The default perturbation distribution of execution trials (hds_pbd.execution).
# Supports displaced in x and y relative to where the demonstrations and the sensor frame
# put them (m); factors on the cap spring's stiffness and on every friction coefficient;
# where the gripper holds the spindle, off the grasp the controller assumes (along its axis
# and across it, m; turned, rad: 1 mm and 1 deg); sensor noise as the contact-state targets
# state it (0.5 mm, 0.5 deg, 0.2 N).
support_offset_m: !UniformVector {min: [-0.002, -0.002], max: [0.002, 0.002]}
spring_scale: !Uniform {min: 0.8, max: 1.2}
friction_scale: !Uniform {min: 0.8, max: 1.2}
grasp_offset_m: !UniformVector {min: [-0.001, -0.001], max: [0.001, 0.001]}
grasp_yaw_rad: !Uniform {min: -0.017453, max: 0.017453}
pose_std: [0.0005, 0.0005, 0.008727, 0.0002]
force_std: 0.2
