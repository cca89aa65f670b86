<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="DeltaPlant" guid="{43e8e7b1-7938-37c4-6575-8b5f9ef316a8}" description="Delta parallel robot plant (the part Adams plays in the paper): lumped rigid-flexible dynamics (rigid active arms and motors, spring-damper parallelogram rods, 6-DOF platform with tool and payload, gravity, friction) driven by joint commands and the electromagnet, SI units." author="deltafmu" version="0.1.0" generationTool="deltafmu 0.1.0" variableNamingConvention="structured" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="DeltaPlant" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="true" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false" />
  <UnitDefinitions>
    <Unit name="m">
      <BaseUnit m="1" />
      <DisplayUnit name="mm" factor="1000" offset="0" />
    </Unit>
    <Unit name="m/s">
      <BaseUnit m="1" s="-1" />
      <DisplayUnit name="mm/s" factor="1000" offset="0" />
    </Unit>
    <Unit name="m/s2">
      <BaseUnit m="1" s="-2" />
    </Unit>
    <Unit name="rad">
      <BaseUnit rad="1" />
      <DisplayUnit name="deg" factor="57.29577951308232" offset="0" />
    </Unit>
    <Unit name="rad/s">
      <BaseUnit s="-1" rad="1" />
      <DisplayUnit name="deg/s" factor="57.29577951308232" offset="0" />
    </Unit>
    <Unit name="rad/s2">
      <BaseUnit s="-2" rad="1" />
      <DisplayUnit name="deg/s2" factor="57.29577951308232" offset="0" />
    </Unit>
    <Unit name="rad/s3">
      <BaseUnit s="-3" rad="1" />
      <DisplayUnit name="deg/s3" factor="57.29577951308232" offset="0" />
    </Unit>
    <Unit name="s">
      <BaseUnit s="1" />
      <DisplayUnit name="ms" factor="1000" offset="0" />
    </Unit>
    <Unit name="kg">
      <BaseUnit kg="1" />
      <DisplayUnit name="g" factor="1000" offset="0" />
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
  <LogCategories>
    <Category name="logStatusError" description="Errors: illegal call sequences, refused values, failed steps (always on)" />
    <Category name="logStatusWarning" description="Warnings" />
    <Category name="logCalls" description="Every FMI function call, by name" />
    <Category name="logEvents" description="Program segments, magnet switching, initialization" />
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="4.73" tolerance="0.000001" stepSize="0.01" />
  <ModelVariables>
    <ScalarVariable name="R" valueReference="0" description="Base (static platform) circumradius R" causality="parameter" variability="fixed">
      <Real unit="m" displayUnit="mm" min="0.0001" max="9.99" start="0.1" />
    </ScalarVariable>
    <ScalarVariable name="r" valueReference="1" description="Moving-platform circumradius r" causality="parameter" variability="fixed">
      <Real unit="m" displayUnit="mm" min="0.0001" max="9.99" start="0.0378" />
    </ScalarVariable>
    <ScalarVariable name="L1" valueReference="2" description="Active arm length L1" causality="parameter" variability="fixed">
      <Real unit="m" displayUnit="mm" min="0.0001" max="9.99" start="0.1172" />
    </ScalarVariable>
    <ScalarVariable name="L2" valueReference="3" description="Passive arm (parallelogram) length L2" causality="parameter" variability="fixed">
      <Real unit="m" displayUnit="mm" min="0.0001" max="9.99" start="0.2912" />
    </ScalarVariable>
    <ScalarVariable name="D" valueReference="4" description="Motor axis below the base plane D" causality="parameter" variability="fixed">
      <Real unit="m" displayUnit="mm" min="0" max="9.99" start="0.0262" />
    </ScalarVariable>
    <ScalarVariable name="d" valueReference="5" description="Tool point below the platform centre d" causality="parameter" variability="fixed">
      <Real unit="m" displayUnit="mm" min="0" max="9.99" start="0.05" />
    </ScalarVariable>
    <ScalarVariable name="m_platform" valueReference="6" description="Platform plate mass" causality="parameter" variability="fixed">
      <Real unit="kg" displayUnit="g" min="0" max="1000" start="0.1" />
    </ScalarVariable>
    <ScalarVariable name="m_tool" valueReference="7" description="Tool (electromagnet) mass" causality="parameter" variability="fixed">
      <Real unit="kg" displayUnit="g" min="0" max="1000" start="0.15" />
    </ScalarVariable>
    <ScalarVariable name="tool_com_depth" valueReference="8" description="Tool centre of mass below the platform centre" causality="parameter" variability="fixed">
      <Real unit="m" displayUnit="mm" min="0" max="9.99" start="0.03" />
    </ScalarVariable>
    <ScalarVariable name="m_payload" valueReference="9" description="Payload mass, attached while the magnet is on" causality="parameter" variability="fixed">
      <Real unit="kg" displayUnit="g" min="0" max="1000" start="0.15" />
    </ScalarVariable>
    <ScalarVariable name="m_rod" valueReference="10" description="Mass of one parallelogram rod (lumped half at each end)" causality="parameter" variability="fixed">
      <Real unit="kg" displayUnit="g" min="0" max="1000" start="0.015" />
    </ScalarVariable>
    <ScalarVariable name="rod_width" valueReference="11" description="Parallelogram width (distance between its two rods)" causality="parameter" variability="fixed">
      <Real unit="m" displayUnit="mm" min="0.0001" max="9.99" start="0.05" />
    </ScalarVariable>
    <ScalarVariable name="m_arm" valueReference="12" description="Active arm mass" causality="parameter" variability="fixed">
      <Real unit="kg" displayUnit="g" min="0" max="1000" start="0.06" />
    </ScalarVariable>
    <ScalarVariable name="arm_com" valueReference="13" description="Active arm centre of mass from the motor axis" causality="parameter" variability="fixed">
      <Real unit="m" displayUnit="mm" min="0.000001" max="9.99" start="0.0586" />
    </ScalarVariable>
    <ScalarVariable name="I_arm" valueReference="14" description="Active arm inertia about the motor axis" causality="parameter" variability="fixed">
      <Real unit="kg.m2" min="0" max="1000000000" start="0.000275" />
    </ScalarVariable>
    <ScalarVariable name="I_rotor" valueReference="15" description="Motor rotor inertia (motor side)" causality="parameter" variability="fixed">
      <Real unit="kg.m2" min="0" max="1000000000" start="0.000003" />
    </ScalarVariable>
    <ScalarVariable name="gear_ratio" valueReference="16" description="Gear ratio (motor turns per arm turn)" causality="parameter" variability="fixed">
      <Real min="1" max="10000" start="10" />
    </ScalarVariable>
    <ScalarVariable name="I_gear" valueReference="17" description="Gearbox inertia referred to the arm" causality="parameter" variability="fixed">
      <Real unit="kg.m2" min="0" max="1000000000" start="0.00002" />
    </ScalarVariable>
    <ScalarVariable name="k_rod" valueReference="18" description="Axial stiffness of one rod (incl. pre-load-spring ball joints)" causality="parameter" variability="fixed">
      <Real unit="N/m" min="1" max="1000000000000" start="30000" />
    </ScalarVariable>
    <ScalarVariable name="c_rod" valueReference="19" description="Axial damping of one rod" causality="parameter" variability="fixed">
      <Real unit="N.s/m" min="0" max="1000000000" start="3.5" />
    </ScalarVariable>
    <ScalarVariable name="preload" valueReference="20" description="Pre-load of the springs holding each parallelogram&apos;s ball cups" causality="parameter" variability="fixed">
      <Real unit="N" min="0" max="1000000" start="20" />
    </ScalarVariable>
    <ScalarVariable name="friction_viscous" valueReference="21" description="Viscous joint friction" causality="parameter" variability="fixed">
      <Real unit="N.m.s/rad" min="0" max="1000000" start="0.01" />
    </ScalarVariable>
    <ScalarVariable name="friction_coulomb" valueReference="22" description="Coulomb joint friction (smoothed)" causality="parameter" variability="fixed">
      <Real unit="N.m" min="0" max="1000000" start="0.05" />
    </ScalarVariable>
    <ScalarVariable name="coulomb_smoothing" valueReference="23" description="Rate at which the smoothed Coulomb term reaches tanh(1)" causality="parameter" variability="fixed">
      <Real unit="rad/s" displayUnit="deg/s" min="0.000000001" max="1000000" start="0.1" />
    </ScalarVariable>
    <ScalarVariable name="g" valueReference="24" description="Gravity along -Z" causality="parameter" variability="fixed">
      <Real unit="m/s2" min="0" max="100" start="9.81" />
    </ScalarVariable>
    <ScalarVariable name="kp" valueReference="25" description="Servo position gain (drive = 2)" causality="parameter" variability="fixed">
      <Real unit="N.m/rad" min="0" max="1000000000" start="60" />
    </ScalarVariable>
    <ScalarVariable name="kv" valueReference="26" description="Servo velocity gain (drive = 2)" causality="parameter" variability="fixed">
      <Real unit="N.m.s/rad" min="0" max="1000000000" start="1.2" />
    </ScalarVariable>
    <ScalarVariable name="ki" valueReference="27" description="Servo integral gain (drive = 2)" causality="parameter" variability="fixed">
      <Real unit="N.m/(rad.s)" min="0" max="1000000000" start="600" />
    </ScalarVariable>
    <ScalarVariable name="tau_max" valueReference="28" description="Servo peak torque (drive = 2)" causality="parameter" variability="fixed">
      <Real unit="N.m" min="0.000000001" max="1000000" start="6" />
    </ScalarVariable>
    <ScalarVariable name="omega_max" valueReference="29" description="Servo no-load speed (drive = 2)" causality="parameter" variability="fixed">
      <Real unit="rad/s" displayUnit="deg/s" min="0.000000001" max="1000000" start="30" />
    </ScalarVariable>
    <ScalarVariable name="h_max" valueReference="30" description="Largest internal integration step of the nonlinear model (dynamics_model = &apos;nonlinear&apos;, or the modal model&apos;s fallback with servo drive or assembly errors)" causality="parameter" variability="fixed">
      <Real unit="s" displayUnit="ms" min="0.0000001" max="0.001" start="0.001" />
    </ScalarVariable>
    <ScalarVariable name="theta_cmd[1]" valueReference="31" description="Commanded joint angle, positive downward" causality="input" variability="continuous">
      <Real unit="rad" displayUnit="deg" min="-3.141592653589793" max="3.141592653589793" start="0" />
    </ScalarVariable>
    <ScalarVariable name="theta_cmd[2]" valueReference="32" description="Commanded joint angle, positive downward" causality="input" variability="continuous">
      <Real unit="rad" displayUnit="deg" min="-3.141592653589793" max="3.141592653589793" start="0" />
    </ScalarVariable>
    <ScalarVariable name="theta_cmd[3]" valueReference="33" description="Commanded joint angle, positive downward" causality="input" variability="continuous">
      <Real unit="rad" displayUnit="deg" min="-3.141592653589793" max="3.141592653589793" start="0" />
    </ScalarVariable>
    <ScalarVariable name="theta[1]" valueReference="34" description="Joint angle (positive downward)" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad" displayUnit="deg" />
    </ScalarVariable>
    <ScalarVariable name="theta[2]" valueReference="35" description="Joint angle (positive downward)" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad" displayUnit="deg" />
    </ScalarVariable>
    <ScalarVariable name="theta[3]" valueReference="36" description="Joint angle (positive downward)" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad" displayUnit="deg" />
    </ScalarVariable>
    <ScalarVariable name="omega[1]" valueReference="37" description="Joint rate" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad/s" displayUnit="deg/s" />
    </ScalarVariable>
    <ScalarVariable name="omega[2]" valueReference="38" description="Joint rate" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad/s" displayUnit="deg/s" />
    </ScalarVariable>
    <ScalarVariable name="omega[3]" valueReference="39" description="Joint rate" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad/s" displayUnit="deg/s" />
    </ScalarVariable>
    <ScalarVariable name="tau[1]" valueReference="40" description="Drive torque on the arm side" causality="output" variability="continuous" initial="calculated">
      <Real unit="N.m" />
    </ScalarVariable>
    <ScalarVariable name="tau[2]" valueReference="41" description="Drive torque on the arm side" causality="output" variability="continuous" initial="calculated">
      <Real unit="N.m" />
    </ScalarVariable>
    <ScalarVariable name="tau[3]" valueReference="42" description="Drive torque on the arm side" causality="output" variability="continuous" initial="calculated">
      <Real unit="N.m" />
    </ScalarVariable>
    <ScalarVariable name="tool.x" valueReference="43" description="Actual tool point from the platform state" causality="output" variability="continuous" initial="calculated">
      <Real unit="m" displayUnit="mm" />
    </ScalarVariable>
    <ScalarVariable name="tool.y" valueReference="44" description="Actual tool point from the platform state" causality="output" variability="continuous" initial="calculated">
      <Real unit="m" displayUnit="mm" />
    </ScalarVariable>
    <ScalarVariable name="tool.z" valueReference="45" description="Actual tool point from the platform state" causality="output" variability="continuous" initial="calculated">
      <Real unit="m" displayUnit="mm" />
    </ScalarVariable>
    <ScalarVariable name="tool_ideal.x" valueReference="46" description="Ideal tool point: forward kinematics of the joint angles" causality="output" variability="continuous" initial="calculated">
      <Real unit="m" displayUnit="mm" />
    </ScalarVariable>
    <ScalarVariable name="tool_ideal.y" valueReference="47" description="Ideal tool point: forward kinematics of the joint angles" causality="output" variability="continuous" initial="calculated">
      <Real unit="m" displayUnit="mm" />
    </ScalarVariable>
    <ScalarVariable name="tool_ideal.z" valueReference="48" description="Ideal tool point: forward kinematics of the joint angles" causality="output" variability="continuous" initial="calculated">
      <Real unit="m" displayUnit="mm" />
    </ScalarVariable>
    <ScalarVariable name="deviation.x" valueReference="49" description="Actual minus ideal tool point" causality="output" variability="continuous" initial="calculated">
      <Real unit="m" displayUnit="mm" />
    </ScalarVariable>
    <ScalarVariable name="deviation.y" valueReference="50" description="Actual minus ideal tool point" causality="output" variability="continuous" initial="calculated">
      <Real unit="m" displayUnit="mm" />
    </ScalarVariable>
    <ScalarVariable name="deviation.z" valueReference="51" description="Actual minus ideal tool point" causality="output" variability="continuous" initial="calculated">
      <Real unit="m" displayUnit="mm" />
    </ScalarVariable>
    <ScalarVariable name="tool_velocity.x" valueReference="52" description="Actual tool velocity" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s" displayUnit="mm/s" />
    </ScalarVariable>
    <ScalarVariable name="tool_velocity.y" valueReference="53" description="Actual tool velocity" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s" displayUnit="mm/s" />
    </ScalarVariable>
    <ScalarVariable name="tool_velocity.z" valueReference="54" description="Actual tool velocity" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s" displayUnit="mm/s" />
    </ScalarVariable>
    <ScalarVariable name="deviation_norm" valueReference="55" description="Euclidean norm of the deviation" causality="output" variability="continuous" initial="calculated">
      <Real unit="m" displayUnit="mm" />
    </ScalarVariable>
    <ScalarVariable name="rod_force[1]" valueReference="56" description="Rod tension: arm 1 rod +, arm 1 rod -, arm 2 rod +, ..." causality="output" variability="continuous" initial="calculated">
      <Real unit="N" />
    </ScalarVariable>
    <ScalarVariable name="rod_force[2]" valueReference="57" description="Rod tension: arm 1 rod +, arm 1 rod -, arm 2 rod +, ..." causality="output" variability="continuous" initial="calculated">
      <Real unit="N" />
    </ScalarVariable>
    <ScalarVariable name="rod_force[3]" valueReference="58" description="Rod tension: arm 1 rod +, arm 1 rod -, arm 2 rod +, ..." causality="output" variability="continuous" initial="calculated">
      <Real unit="N" />
    </ScalarVariable>
    <ScalarVariable name="rod_force[4]" valueReference="59" description="Rod tension: arm 1 rod +, arm 1 rod -, arm 2 rod +, ..." causality="output" variability="continuous" initial="calculated">
      <Real unit="N" />
    </ScalarVariable>
    <ScalarVariable name="rod_force[5]" valueReference="60" description="Rod tension: arm 1 rod +, arm 1 rod -, arm 2 rod +, ..." causality="output" variability="continuous" initial="calculated">
      <Real unit="N" />
    </ScalarVariable>
    <ScalarVariable name="rod_force[6]" valueReference="61" description="Rod tension: arm 1 rod +, arm 1 rod -, arm 2 rod +, ..." causality="output" variability="continuous" initial="calculated">
      <Real unit="N" />
    </ScalarVariable>
    <ScalarVariable name="tilt" valueReference="62" description="Platform tilt from horizontal" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad" displayUnit="deg" />
    </ScalarVariable>
    <ScalarVariable name="energy_kinetic" valueReference="63" description="Kinetic energy of arms and platform" causality="output" variability="continuous" initial="calculated">
      <Real unit="J" />
    </ScalarVariable>
    <ScalarVariable name="energy_potential" valueReference="64" description="Gravity plus elastic potential energy" causality="output" variability="continuous" initial="calculated">
      <Real unit="J" />
    </ScalarVariable>
    <ScalarVariable name="zero_offset[1]" valueReference="65" description="Encoder zero offset of arm 1: physical angle = reported angle + offset (assembly error; the planner and tool_ideal stay nominal)" causality="parameter" variability="fixed">
      <Real unit="rad" displayUnit="deg" min="-0.5" max="0.5" start="0" />
    </ScalarVariable>
    <ScalarVariable name="zero_offset[2]" valueReference="66" description="Encoder zero offset of arm 2: physical angle = reported angle + offset (assembly error; the planner and tool_ideal stay nominal)" causality="parameter" variability="fixed">
      <Real unit="rad" displayUnit="deg" min="-0.5" max="0.5" start="0" />
    </ScalarVariable>
    <ScalarVariable name="zero_offset[3]" valueReference="67" description="Encoder zero offset of arm 3: physical angle = reported angle + offset (assembly error; the planner and tool_ideal stay nominal)" causality="parameter" variability="fixed">
      <Real unit="rad" displayUnit="deg" min="-0.5" max="0.5" start="0" />
    </ScalarVariable>
    <ScalarVariable name="base_radial_error[1]" valueReference="68" description="Radial position error of arm 1&apos;s base joint (motor axis), + outward (assembly error)" causality="parameter" variability="fixed">
      <Real unit="m" displayUnit="mm" min="-0.05" max="0.05" start="0" />
    </ScalarVariable>
    <ScalarVariable name="base_radial_error[2]" valueReference="69" description="Radial position error of arm 2&apos;s base joint (motor axis), + outward (assembly error)" causality="parameter" variability="fixed">
      <Real unit="m" displayUnit="mm" min="-0.05" max="0.05" start="0" />
    </ScalarVariable>
    <ScalarVariable name="base_radial_error[3]" valueReference="70" description="Radial position error of arm 3&apos;s base joint (motor axis), + outward (assembly error)" causality="parameter" variability="fixed">
      <Real unit="m" displayUnit="mm" min="-0.05" max="0.05" start="0" />
    </ScalarVariable>
    <ScalarVariable name="base_height_error[1]" valueReference="71" description="Height error of arm 1&apos;s base joint (motor axis), + up (assembly error)" causality="parameter" variability="fixed">
      <Real unit="m" displayUnit="mm" min="-0.05" max="0.05" start="0" />
    </ScalarVariable>
    <ScalarVariable name="base_height_error[2]" valueReference="72" description="Height error of arm 2&apos;s base joint (motor axis), + up (assembly error)" causality="parameter" variability="fixed">
      <Real unit="m" displayUnit="mm" min="-0.05" max="0.05" start="0" />
    </ScalarVariable>
    <ScalarVariable name="base_height_error[3]" valueReference="73" description="Height error of arm 3&apos;s base joint (motor axis), + up (assembly error)" causality="parameter" variability="fixed">
      <Real unit="m" displayUnit="mm" min="-0.05" max="0.05" start="0" />
    </ScalarVariable>
    <ScalarVariable name="L1_error[1]" valueReference="74" description="Length error of active (upper) arm 1: L1 + error (manufacturing error)" causality="parameter" variability="fixed">
      <Real unit="m" displayUnit="mm" min="-0.05" max="0.05" start="0" />
    </ScalarVariable>
    <ScalarVariable name="L1_error[2]" valueReference="75" description="Length error of active (upper) arm 2: L1 + error (manufacturing error)" causality="parameter" variability="fixed">
      <Real unit="m" displayUnit="mm" min="-0.05" max="0.05" start="0" />
    </ScalarVariable>
    <ScalarVariable name="L1_error[3]" valueReference="76" description="Length error of active (upper) arm 3: L1 + error (manufacturing error)" causality="parameter" variability="fixed">
      <Real unit="m" displayUnit="mm" min="-0.05" max="0.05" start="0" />
    </ScalarVariable>
    <ScalarVariable name="rod_length_error[1]" valueReference="77" description="Length error of rod 1 (arm 1 rod +, arm 1 rod -, arm 2 rod +, ...): L2 + error; unequal rods of a parallelogram tilt the platform (manufacturing error)" causality="parameter" variability="fixed">
      <Real unit="m" displayUnit="mm" min="-0.05" max="0.05" start="0" />
    </ScalarVariable>
    <ScalarVariable name="rod_length_error[2]" valueReference="78" description="Length error of rod 2 (arm 1 rod +, arm 1 rod -, arm 2 rod +, ...): L2 + error; unequal rods of a parallelogram tilt the platform (manufacturing error)" causality="parameter" variability="fixed">
      <Real unit="m" displayUnit="mm" min="-0.05" max="0.05" start="0" />
    </ScalarVariable>
    <ScalarVariable name="rod_length_error[3]" valueReference="79" description="Length error of rod 3 (arm 1 rod +, arm 1 rod -, arm 2 rod +, ...): L2 + error; unequal rods of a parallelogram tilt the platform (manufacturing error)" causality="parameter" variability="fixed">
      <Real unit="m" displayUnit="mm" min="-0.05" max="0.05" start="0" />
    </ScalarVariable>
    <ScalarVariable name="rod_length_error[4]" valueReference="80" description="Length error of rod 4 (arm 1 rod +, arm 1 rod -, arm 2 rod +, ...): L2 + error; unequal rods of a parallelogram tilt the platform (manufacturing error)" causality="parameter" variability="fixed">
      <Real unit="m" displayUnit="mm" min="-0.05" max="0.05" start="0" />
    </ScalarVariable>
    <ScalarVariable name="rod_length_error[5]" valueReference="81" description="Length error of rod 5 (arm 1 rod +, arm 1 rod -, arm 2 rod +, ...): L2 + error; unequal rods of a parallelogram tilt the platform (manufacturing error)" causality="parameter" variability="fixed">
      <Real unit="m" displayUnit="mm" min="-0.05" max="0.05" start="0" />
    </ScalarVariable>
    <ScalarVariable name="rod_length_error[6]" valueReference="82" description="Length error of rod 6 (arm 1 rod +, arm 1 rod -, arm 2 rod +, ...): L2 + error; unequal rods of a parallelogram tilt the platform (manufacturing error)" causality="parameter" variability="fixed">
      <Real unit="m" displayUnit="mm" min="-0.05" max="0.05" start="0" />
    </ScalarVariable>
    <ScalarVariable name="drive" valueReference="83" description="1 = prescribed motion (Adams motion drive), 2 = servo motor" causality="parameter" variability="fixed">
      <Integer min="1" max="2" start="1" />
    </ScalarVariable>
    <ScalarVariable name="input_interpolation" valueReference="84" description="1 = C1 cubic through the setpoints, two communication steps late, 2 = linear between the setpoints, one communication step late, 3 = each setpoint held over its step (the joints jump; the nonlinear model runs)" causality="parameter" variability="fixed">
      <Integer min="1" max="3" start="1" />
    </ScalarVariable>
    <ScalarVariable name="feedforward" valueReference="85" description="Servo inertia/friction feed-forward (drive = 2)" causality="parameter" variability="fixed">
      <Boolean start="true" />
    </ScalarVariable>
    <ScalarVariable name="magnet" valueReference="86" description="Electromagnet command" causality="input" variability="discrete">
      <Boolean start="false" />
    </ScalarVariable>
    <ScalarVariable name="magnet_on" valueReference="87" description="Payload attached" causality="output" variability="discrete" initial="calculated">
      <Boolean />
    </ScalarVariable>
    <ScalarVariable name="dynamics_model" valueReference="88" description="Equations of motion: &apos;modal&apos; (the default: rigid motion of the command plus the platform&apos;s deflection linearised over each step and propagated exactly in its modes over 10 ms steps, defect-corrected; prescribed drive without assembly errors or held setpoints, else as &apos;nonlinear&apos;) or &apos;nonlinear&apos; (full nonlinear model, RK4 at the automatic step, the reference)" causality="parameter" variability="fixed">
      <String start="modal" />
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="35" dependencies="" />
      <Unknown index="36" dependencies="" />
      <Unknown index="37" dependencies="" />
      <Unknown index="38" dependencies="" />
      <Unknown index="39" dependencies="" />
      <Unknown index="40" dependencies="" />
      <Unknown index="41" dependencies="" />
      <Unknown index="42" dependencies="" />
      <Unknown index="43" dependencies="" />
      <Unknown index="44" dependencies="" />
      <Unknown index="45" dependencies="" />
      <Unknown index="46" dependencies="" />
      <Unknown index="47" dependencies="" />
      <Unknown index="48" dependencies="" />
      <Unknown index="49" dependencies="" />
      <Unknown index="50" dependencies="" />
      <Unknown index="51" dependencies="" />
      <Unknown index="52" dependencies="" />
      <Unknown index="53" dependencies="" />
      <Unknown index="54" dependencies="" />
      <Unknown index="55" dependencies="" />
      <Unknown index="56" dependencies="" />
      <Unknown index="57" dependencies="" />
      <Unknown index="58" dependencies="" />
      <Unknown index="59" dependencies="" />
      <Unknown index="60" dependencies="" />
      <Unknown index="61" dependencies="" />
      <Unknown index="62" dependencies="" />
      <Unknown index="63" dependencies="" />
      <Unknown index="64" dependencies="" />
      <Unknown index="65" dependencies="" />
      <Unknown index="88" dependencies="" />
    </Outputs>
    <InitialUnknowns>
      <Unknown index="35" />
      <Unknown index="36" />
      <Unknown index="37" />
      <Unknown index="38" />
      <Unknown index="39" />
      <Unknown index="40" />
      <Unknown index="41" />
      <Unknown index="42" />
      <Unknown index="43" />
      <Unknown index="44" />
      <Unknown index="45" />
      <Unknown index="46" />
      <Unknown index="47" />
      <Unknown index="48" />
      <Unknown index="49" />
      <Unknown index="50" />
      <Unknown index="51" />
      <Unknown index="52" />
      <Unknown index="53" />
      <Unknown index="54" />
      <Unknown index="55" />
      <Unknown index="56" />
      <Unknown index="57" />
      <Unknown index="58" />
      <Unknown index="59" />
      <Unknown index="60" />
      <Unknown index="61" />
      <Unknown index="62" />
      <Unknown index="63" />
      <Unknown index="64" />
      <Unknown index="65" />
      <Unknown index="88" />
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
