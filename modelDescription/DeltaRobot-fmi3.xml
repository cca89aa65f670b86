<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="DeltaRobot" instantiationToken="{0d9cf4bf-48be-5fe7-cf14-bea1c0a50350}" description="Delta parallel robot: joint trajectory planner (sine-modified, trapezoid, quintic, Adams STEP profiles) and lumped rigid-flexible dynamics (rigid active arms and motors, spring-damper parallelogram rods, 6-DOF platform with tool and payload, gravity, friction), SI units." author="deltafmu" version="0.1.0" generationTool="deltafmu fmi3-export 0.1.0" variableNamingConvention="structured">
  <CoSimulation modelIdentifier="DeltaRobot" canHandleVariableCommunicationStepSize="true" canBeInstantiatedOnlyOncePerProcess="false" canGetAndSetFMUState="true" canSerializeFMUState="true" providesDirectionalDerivatives="false" providesAdjointDerivatives="false" maxOutputDerivativeOrder="0" providesIntermediateUpdate="false" mightReturnEarlyFromDoStep="false" canReturnEarlyAfterIntermediateUpdate="false" hasEventMode="false" providesEvaluateDiscreteStates="false" />
  <UnitDefinitions>
    <Unit name="m">
      <BaseUnit m="1" />
      <DisplayUnit name="mm" factor="1000.0" offset="0.0" />
    </Unit>
    <Unit name="m/s">
      <BaseUnit m="1" s="-1" />
      <DisplayUnit name="mm/s" factor="1000.0" offset="0.0" />
    </Unit>
    <Unit name="m/s2">
      <BaseUnit m="1" s="-2" />
    </Unit>
    <Unit name="rad">
      <BaseUnit rad="1" />
      <DisplayUnit name="deg" factor="57.29577951308232" offset="0.0" />
    </Unit>
    <Unit name="rad/s">
      <BaseUnit s="-1" rad="1" />
      <DisplayUnit name="deg/s" factor="57.29577951308232" offset="0.0" />
    </Unit>
    <Unit name="rad/s2">
      <BaseUnit s="-2" rad="1" />
      <DisplayUnit name="deg/s2" factor="57.29577951308232" offset="0.0" />
    </Unit>
    <Unit name="rad/s3">
      <BaseUnit s="-3" rad="1" />
      <DisplayUnit name="deg/s3" factor="57.29577951308232" offset="0.0" />
    </Unit>
    <Unit name="s">
      <BaseUnit s="1" />
      <DisplayUnit name="ms" factor="1000.0" offset="0.0" />
    </Unit>
    <Unit name="kg">
      <BaseUnit kg="1" />
      <DisplayUnit name="g" factor="1000.0" offset="0.0" />
    </Unit>
    <Unit name="kg.m2">
      <BaseUnit kg="1" m="2" />
    </Unit>
    <Unit name="N">
      <BaseUnit kg="1" m="1" s="-2" />
    </Unit>
    <Unit name="N/m">
      <BaseUnit kg="1" s="-2" />
    </Unit>
    <Unit name="N.s/m">
      <BaseUnit kg="1" s="-1" />
    </Unit>
    <Unit name="N.m">
      <BaseUnit kg="1" m="2" s="-2" />
    </Unit>
    <Unit name="N.m.s/rad">
      <BaseUnit kg="1" m="2" s="-1" rad="-1" />
    </Unit>
    <Unit name="N.m/rad">
      <BaseUnit kg="1" m="2" s="-2" rad="-1" />
    </Unit>
    <Unit name="J">
      <BaseUnit kg="1" m="2" s="-2" />
    </Unit>
    <Unit name="N.m/(rad.s)">
      <BaseUnit kg="1" m="2" s="-3" rad="-1" />
    </Unit>
  </UnitDefinitions>
  <TypeDefinitions>
    <Float64Type name="J" unit="J" />
    <Float64Type name="N" unit="N" />
    <Float64Type name="N.m" unit="N.m" />
    <Float64Type name="N.m.s/rad" unit="N.m.s/rad" />
    <Float64Type name="N.m/(rad.s)" unit="N.m/(rad.s)" />
    <Float64Type name="N.m/rad" unit="N.m/rad" />
    <Float64Type name="N.s/m" unit="N.s/m" />
    <Float64Type name="N/m" unit="N/m" />
    <Float64Type name="kg.m2" unit="kg.m2" />
    <Float64Type name="kg:g" unit="kg" displayUnit="g" />
    <Float64Type name="m/s2" unit="m/s2" />
    <Float64Type name="m/s:mm/s" unit="m/s" displayUnit="mm/s" />
    <Float64Type name="m:mm" unit="m" displayUnit="mm" />
    <Float64Type name="rad/s2:deg/s2" unit="rad/s2" displayUnit="deg/s2" />
    <Float64Type name="rad/s3:deg/s3" unit="rad/s3" displayUnit="deg/s3" />
    <Float64Type name="rad/s:deg/s" unit="rad/s" displayUnit="deg/s" />
    <Float64Type name="rad:deg" unit="rad" displayUnit="deg" />
    <Float64Type name="s" unit="s" />
    <Float64Type name="s:ms" unit="s" displayUnit="ms" />
  </TypeDefinitions>
  <LogCategories>
    <Category name="logStatusError" description="Errors: illegal call sequences, refused values, failed steps (always on)" />
    <Category name="logStatusWarning" description="Warnings" />
    <Category name="logCalls" description="Every FMI function call, by name" />
    <Category name="logEvents" description="Program segments, magnet switching, initialization" />
  </LogCategories>
  <DefaultExperiment startTime="0.0" stopTime="4.73" tolerance="1e-6" stepSize="0.01" />
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous" description="Simulation time" declaredType="s" />
    <Float64 name="R" valueReference="1" description="Base (static platform) circumradius R" causality="parameter" variability="fixed" declaredType="m:mm" min="0.0001" max="9.99" start="0.1" />
    <Float64 name="r" valueReference="2" description="Moving-platform circumradius r" causality="parameter" variability="fixed" declaredType="m:mm" min="0.0001" max="9.99" start="0.0378" />
    <Float64 name="L1" valueReference="3" description="Active arm length L1" causality="parameter" variability="fixed" declaredType="m:mm" min="0.0001" max="9.99" start="0.1172" />
    <Float64 name="L2" valueReference="4" description="Passive arm (parallelogram) length L2" causality="parameter" variability="fixed" declaredType="m:mm" min="0.0001" max="9.99" start="0.2912" />
    <Float64 name="D" valueReference="5" description="Motor axis below the base plane D" causality="parameter" variability="fixed" declaredType="m:mm" min="0.0" max="9.99" start="0.0262" />
    <Float64 name="d" valueReference="6" description="Tool point below the platform centre d" causality="parameter" variability="fixed" declaredType="m:mm" min="0.0" max="9.99" start="0.05" />
    <Float64 name="m_platform" valueReference="7" description="Platform plate mass" causality="parameter" variability="fixed" declaredType="kg:g" min="0.0" max="1000.0" start="0.1" />
    <Float64 name="m_tool" valueReference="8" description="Tool (electromagnet) mass" causality="parameter" variability="fixed" declaredType="kg:g" min="0.0" max="1000.0" start="0.15" />
    <Float64 name="tool_com_depth" valueReference="9" description="Tool centre of mass below the platform centre" causality="parameter" variability="fixed" declaredType="m:mm" min="0.0" max="9.99" start="0.03" />
    <Float64 name="m_payload" valueReference="10" description="Payload mass, attached while the magnet is on" causality="parameter" variability="fixed" declaredType="kg:g" min="0.0" max="1000.0" start="0.15" />
    <Float64 name="m_rod" valueReference="11" description="Mass of one parallelogram rod (lumped half at each end)" causality="parameter" variability="fixed" declaredType="kg:g" min="0.0" max="1000.0" start="0.015" />
    <Float64 name="rod_width" valueReference="12" description="Parallelogram width (distance between its two rods)" causality="parameter" variability="fixed" declaredType="m:mm" min="0.0001" max="9.99" start="0.05" />
    <Float64 name="m_arm" valueReference="13" description="Active arm mass" causality="parameter" variability="fixed" declaredType="kg:g" min="0.0" max="1000.0" start="0.06" />
    <Float64 name="arm_com" valueReference="14" description="Active arm centre of mass from the motor axis" causality="parameter" variability="fixed" declaredType="m:mm" min="1e-6" max="9.99" start="0.0586" />
    <Float64 name="I_arm" valueReference="15" description="Active arm inertia about the motor axis" causality="parameter" variability="fixed" declaredType="kg.m2" min="0.0" max="1000000000.0" start="0.000275" />
    <Float64 name="I_rotor" valueReference="16" description="Motor rotor inertia (motor side)" causality="parameter" variability="fixed" declaredType="kg.m2" min="0.0" max="1000000000.0" start="3e-6" />
    <Float64 name="gear_ratio" valueReference="17" description="Gear ratio (motor turns per arm turn)" causality="parameter" variability="fixed" min="1.0" max="10000.0" start="10.0" />
    <Float64 name="I_gear" valueReference="18" description="Gearbox inertia referred to the arm" causality="parameter" variability="fixed" declaredType="kg.m2" min="0.0" max="1000000000.0" start="2e-5" />
    <Float64 name="k_rod" valueReference="19" description="Axial stiffness of one rod (incl. pre-load-spring ball joints)" causality="parameter" variability="fixed" declaredType="N/m" min="1.0" max="1000000000000.0" start="30000.0" />
    <Float64 name="c_rod" valueReference="20" description="Axial damping of one rod" causality="parameter" variability="fixed" declaredType="N.s/m" min="0.0" max="1000000000.0" start="3.5" />
    <Float64 name="preload" valueReference="21" description="Pre-load of the springs holding each parallelogram's ball cups" causality="parameter" variability="fixed" declaredType="N" min="0.0" max="1000000.0" start="20.0" />
    <Float64 name="friction_viscous" valueReference="22" description="Viscous joint friction" causality="parameter" variability="fixed" declaredType="N.m.s/rad" min="0.0" max="1000000.0" start="0.01" />
    <Float64 name="friction_coulomb" valueReference="23" description="Coulomb joint friction (smoothed)" causality="parameter" variability="fixed" declaredType="N.m" min="0.0" max="1000000.0" start="0.05" />
    <Float64 name="coulomb_smoothing" valueReference="24" description="Rate at which the smoothed Coulomb term reaches tanh(1)" causality="parameter" variability="fixed" declaredType="rad/s:deg/s" min="1e-9" max="1000000.0" start="0.1" />
    <Float64 name="g" valueReference="25" description="Gravity along -Z" causality="parameter" variability="fixed" declaredType="m/s2" min="0.0" max="100.0" start="9.81" />
    <Float64 name="kp" valueReference="26" description="Servo position gain (drive = 2)" causality="parameter" variability="fixed" declaredType="N.m/rad" min="0.0" max="1000000000.0" start="60.0" />
    <Float64 name="kv" valueReference="27" description="Servo velocity gain (drive = 2)" causality="parameter" variability="fixed" declaredType="N.m.s/rad" min="0.0" max="1000000000.0" start="1.2" />
    <Float64 name="ki" valueReference="28" description="Servo integral gain (drive = 2)" causality="parameter" variability="fixed" declaredType="N.m/(rad.s)" min="0.0" max="1000000000.0" start="600.0" />
    <Float64 name="tau_max" valueReference="29" description="Servo peak torque (drive = 2)" causality="parameter" variability="fixed" declaredType="N.m" min="1e-9" max="1000000.0" start="6.0" />
    <Float64 name="omega_max" valueReference="30" description="Servo no-load speed (drive = 2)" causality="parameter" variability="fixed" declaredType="rad/s:deg/s" min="1e-9" max="1000000.0" start="30.0" />
    <Float64 name="v_max" valueReference="31" description="Planner joint speed limit of the leading axis" causality="parameter" variability="fixed" declaredType="rad/s:deg/s" min="1e-6" max="1000.0" start="1.5707963267948966" />
    <Float64 name="T1" valueReference="32" description="Sine profile acceleration time T1; 0 = the smallest within a_max and j_max" causality="parameter" variability="fixed" declaredType="s:ms" min="0.0" max="100.0" start="0.2" />
    <Float64 name="a_max" valueReference="33" description="Planner joint acceleration limit" causality="parameter" variability="fixed" declaredType="rad/s2:deg/s2" min="1e-6" max="10000000.0" start="15.707963267948966" />
    <Float64 name="j_max" valueReference="34" description="Planner joint jerk limit" causality="parameter" variability="fixed" declaredType="rad/s3:deg/s3" min="1e-6" max="1000000000.0" start="246.7401100272339" />
    <Float64 name="sample_interval" valueReference="35" description="Planner sampling interval (the paper's 0.01 s)" causality="parameter" variability="fixed" declaredType="s:ms" min="1e-6" max="10.0" start="0.01" />
    <Float64 name="h_max" valueReference="36" description="Largest internal integration step of the nonlinear model (dynamics_model = 'nonlinear', or the modal model's fallback with servo drive or assembly errors)" causality="parameter" variability="fixed" declaredType="s:ms" min="1e-7" max="0.001" start="0.001" />
    <Float64 name="theta_cmd" valueReference="37" description="Commanded joint angle (mode = 2), positive downward" causality="input" variability="continuous" declaredType="rad:deg" min="-3.141592653589793" max="3.141592653589793" start="0.0 0.0 0.0">
      <Dimension start="3" />
    </Float64>
    <Float64 name="theta" valueReference="40" description="Joint angle (positive downward)" causality="output" variability="continuous" initial="calculated" declaredType="rad:deg">
      <Dimension start="3" />
    </Float64>
    <Float64 name="omega" valueReference="43" description="Joint rate" causality="output" variability="continuous" initial="calculated" declaredType="rad/s:deg/s">
      <Dimension start="3" />
    </Float64>
    <Float64 name="tau" valueReference="46" description="Drive torque on the arm side" causality="output" variability="continuous" initial="calculated" declaredType="N.m">
      <Dimension start="3" />
    </Float64>
    <Float64 name="theta_ref" valueReference="49" description="Commanded (planned) joint angle" causality="output" variability="continuous" initial="calculated" declaredType="rad:deg">
      <Dimension start="3" />
    </Float64>
    <Float64 name="tool.x" valueReference="52" description="Actual tool point from the platform state" causality="output" variability="continuous" initial="calculated" declaredType="m:mm" />
    <Float64 name="tool.y" valueReference="53" description="Actual tool point from the platform state" causality="output" variability="continuous" initial="calculated" declaredType="m:mm" />
    <Float64 name="tool.z" valueReference="54" description="Actual tool point from the platform state" causality="output" variability="continuous" initial="calculated" declaredType="m:mm" />
    <Float64 name="tool_ideal.x" valueReference="55" description="Ideal tool point: forward kinematics of the joint angles" causality="output" variability="continuous" initial="calculated" declaredType="m:mm" />
    <Float64 name="tool_ideal.y" valueReference="56" description="Ideal tool point: forward kinematics of the joint angles" causality="output" variability="continuous" initial="calculated" declaredType="m:mm" />
    <Float64 name="tool_ideal.z" valueReference="57" description="Ideal tool point: forward kinematics of the joint angles" causality="output" variability="continuous" initial="calculated" declaredType="m:mm" />
    <Float64 name="deviation.x" valueReference="58" description="Actual minus ideal tool point" causality="output" variability="continuous" initial="calculated" declaredType="m:mm" />
    <Float64 name="deviation.y" valueReference="59" description="Actual minus ideal tool point" causality="output" variability="continuous" initial="calculated" declaredType="m:mm" />
    <Float64 name="deviation.z" valueReference="60" description="Actual minus ideal tool point" causality="output" variability="continuous" initial="calculated" declaredType="m:mm" />
    <Float64 name="tool_velocity.x" valueReference="71" description="Actual tool velocity" causality="output" variability="continuous" initial="calculated" declaredType="m/s:mm/s" />
    <Float64 name="tool_velocity.y" valueReference="72" description="Actual tool velocity" causality="output" variability="continuous" initial="calculated" declaredType="m/s:mm/s" />
    <Float64 name="tool_velocity.z" valueReference="73" description="Actual tool velocity" causality="output" variability="continuous" initial="calculated" declaredType="m/s:mm/s" />
    <Float64 name="deviation_norm" valueReference="61" description="Euclidean norm of the deviation" causality="output" variability="continuous" initial="calculated" declaredType="m:mm" />
    <Float64 name="rod_force" valueReference="62" description="Rod tension: arm 1 rod +, arm 1 rod -, arm 2 rod +, ..." causality="output" variability="continuous" initial="calculated" declaredType="N">
      <Dimension start="6" />
    </Float64>
    <Float64 name="tilt" valueReference="68" description="Platform tilt from horizontal" causality="output" variability="continuous" initial="calculated" declaredType="rad:deg" />
    <Float64 name="energy_kinetic" valueReference="69" description="Kinetic energy of arms and platform" causality="output" variability="continuous" initial="calculated" declaredType="J" />
    <Float64 name="energy_potential" valueReference="70" description="Gravity plus elastic potential energy" causality="output" variability="continuous" initial="calculated" declaredType="J" />
    <Float64 name="zero_offset" valueReference="74" description="Encoder zero offset of arm 1: physical angle = reported angle + offset (assembly error; the planner and tool_ideal stay nominal)" causality="parameter" variability="fixed" declaredType="rad:deg" min="-0.5" max="0.5" start="0.0 0.0 0.0">
      <Dimension start="3" />
    </Float64>
    <Float64 name="base_radial_error" valueReference="77" description="Radial position error of arm 1's base joint (motor axis), + outward (assembly error)" causality="parameter" variability="fixed" declaredType="m:mm" min="-0.05" max="0.05" start="0.0 0.0 0.0">
      <Dimension start="3" />
    </Float64>
    <Float64 name="base_height_error" valueReference="80" description="Height error of arm 1's base joint (motor axis), + up (assembly error)" causality="parameter" variability="fixed" declaredType="m:mm" min="-0.05" max="0.05" start="0.0 0.0 0.0">
      <Dimension start="3" />
    </Float64>
    <Float64 name="L1_error" valueReference="83" description="Length error of active (upper) arm 1: L1 + error (manufacturing error)" causality="parameter" variability="fixed" declaredType="m:mm" min="-0.05" max="0.05" start="0.0 0.0 0.0">
      <Dimension start="3" />
    </Float64>
    <Float64 name="rod_length_error" valueReference="86" description="Length error of rod 1 (arm 1 rod +, arm 1 rod -, arm 2 rod +, ...): L2 + error; unequal rods of a parallelogram tilt the platform (manufacturing error)" causality="parameter" variability="fixed" declaredType="m:mm" min="-0.05" max="0.05" start="0.0 0.0 0.0 0.0 0.0 0.0">
      <Dimension start="6" />
    </Float64>
    <Int32 name="mode" valueReference="92" description="1 = run the internal program, 2 = follow the theta_cmd inputs" causality="parameter" variability="fixed" min="1" max="2" start="1" />
    <Int32 name="drive" valueReference="93" description="1 = prescribed motion (Adams motion drive), 2 = servo motor" causality="parameter" variability="fixed" min="1" max="2" start="1" />
    <Int32 name="profile" valueReference="94" description="1 = sine, 2 = trapezoid, 3 = quintic, 4 = adams-step" causality="parameter" variability="fixed" min="1" max="4" start="1" />
    <Int32 name="input_interpolation" valueReference="95" description="1 = C1 cubic through the setpoints, two communication steps late, 2 = linear between the setpoints, one communication step late, 3 = each setpoint held over its step (the joints jump; the nonlinear model runs)" causality="parameter" variability="fixed" min="1" max="3" start="1" />
    <Int32 name="substeps" valueReference="96" description="Sub-moves per move (Cartesian interpolation points; the paper's co-sim 2)" causality="parameter" variability="fixed" min="1" max="1000" start="1" />
    <Int32 name="segment" valueReference="97" description="Current program segment (1-based; 0 before the first move)" causality="output" variability="discrete" initial="calculated" />
    <Boolean name="feedforward" valueReference="98" description="Servo inertia/friction feed-forward (drive = 2)" causality="parameter" variability="fixed" start="true" />
    <Boolean name="magnet" valueReference="99" description="Electromagnet command (mode = 2)" causality="input" variability="discrete" start="false" />
    <Boolean name="magnet_on" valueReference="100" description="Payload attached" causality="output" variability="discrete" initial="calculated" />
    <Boolean name="done" valueReference="101" description="The internal program has finished" causality="output" variability="discrete" initial="calculated" />
    <String name="program" valueReference="102" description="Program (mode = 1): 'gate', a TOML/JSON file path (relative paths: resources/ first), or inline TOML/JSON text" causality="parameter" variability="fixed">
      <Start value="gate" />
    </String>
    <String name="dynamics_model" valueReference="103" description="Equations of motion: 'modal' (the default: rigid motion of the command plus the platform's deflection linearised over each step and propagated exactly in its modes over 10 ms steps, defect-corrected; prescribed drive without assembly errors or held setpoints, else as 'nonlinear') or 'nonlinear' (full nonlinear model, RK4 at the automatic step, the reference)" causality="parameter" variability="fixed">
      <Start value="modal" />
    </String>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="40" dependencies="" />
    <Output valueReference="43" dependencies="" />
    <Output valueReference="46" dependencies="" />
    <Output valueReference="49" dependencies="" />
    <Output valueReference="52" dependencies="" />
    <Output valueReference="53" dependencies="" />
    <Output valueReference="54" dependencies="" />
    <Output valueReference="55" dependencies="" />
    <Output valueReference="56" dependencies="" />
    <Output valueReference="57" dependencies="" />
    <Output valueReference="58" dependencies="" />
    <Output valueReference="59" dependencies="" />
    <Output valueReference="60" dependencies="" />
    <Output valueReference="71" dependencies="" />
    <Output valueReference="72" dependencies="" />
    <Output valueReference="73" dependencies="" />
    <Output valueReference="61" dependencies="" />
    <Output valueReference="62" dependencies="" />
    <Output valueReference="68" dependencies="" />
    <Output valueReference="69" dependencies="" />
    <Output valueReference="70" dependencies="" />
    <Output valueReference="97" dependencies="" />
    <Output valueReference="100" dependencies="" />
    <Output valueReference="101" dependencies="" />
    <InitialUnknown valueReference="40" dependencies="" />
    <InitialUnknown valueReference="43" dependencies="" />
    <InitialUnknown valueReference="46" dependencies="" />
    <InitialUnknown valueReference="49" dependencies="" />
    <InitialUnknown valueReference="52" dependencies="" />
    <InitialUnknown valueReference="53" dependencies="" />
    <InitialUnknown valueReference="54" dependencies="" />
    <InitialUnknown valueReference="55" dependencies="" />
    <InitialUnknown valueReference="56" dependencies="" />
    <InitialUnknown valueReference="57" dependencies="" />
    <InitialUnknown valueReference="58" dependencies="" />
    <InitialUnknown valueReference="59" dependencies="" />
    <InitialUnknown valueReference="60" dependencies="" />
    <InitialUnknown valueReference="71" dependencies="" />
    <InitialUnknown valueReference="72" dependencies="" />
    <InitialUnknown valueReference="73" dependencies="" />
    <InitialUnknown valueReference="61" dependencies="" />
    <InitialUnknown valueReference="62" dependencies="" />
    <InitialUnknown valueReference="68" dependencies="" />
    <InitialUnknown valueReference="69" dependencies="" />
    <InitialUnknown valueReference="70" dependencies="" />
    <InitialUnknown valueReference="97" dependencies="" />
    <InitialUnknown valueReference="100" dependencies="" />
    <InitialUnknown valueReference="101" dependencies="" />
  </ModelStructure>
</fmiModelDescription>
