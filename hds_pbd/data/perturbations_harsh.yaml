# A harsher perturbation distribution, for stress runs of execution trials: supports
# displaced up to 3 mm in x and y (beyond the rebate's 2 mm clearance on each side of the
# spindle), the cap spring's stiffness and every friction coefficient scaled by 0.6-1.4,
# the grasp off by up to 2 mm and 2 deg; the same sensor noise as the default (0.5 mm,
# 0.5 deg, 0.2 N).
support_offset_m: !UniformVector {min: [-0.003, -0.003], max: [0.003, 0.003]}
spring_scale: !Uniform {min: 0.6, max: 1.4}
friction_scale: !Uniform {min: 0.6, max: 1.4}
grasp_offset_m: !UniformVector {min: [-0.002, -0.002], max: [0.002, 0.002]}
grasp_yaw_rad: !Uniform {min: -0.034907, max: 0.034907}
pose_std: [0.0005, 0.0005, 0.008727, 0.0002]
force_std: 0.2
