<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="DeltaPlanner" instantiationToken="{b9a7767c-9f09-c0c1-5531-c7fd5b72674b}" description="Delta parallel robot joint trajectory planner (the part Simulink plays in the paper): a Cartesian program planned in joint space with the sine-modified, trapezoid, quintic or Adams STEP profile; joint commands with their first and second derivatives, and the electromagnet, SI units." author="deltafmu" version="0.1.0" generationTool="deltafmu fmi3-export 0.1.0" variableNamingConvention="structured">
  <CoSimulation modelIdentifier="DeltaPlanner" canHandleVariableCommunicationStepSize="true" canBeInstantiatedOnlyOncePerProcess="false" canGetAndSetFMUState="true" canSerializeFMUState="true" providesDirectionalDerivatives="false" providesAdjointDerivatives="false" maxOutputDerivativeOrder="2" providesIntermediateUpdate="false" mightReturnEarlyFromDoStep="false" canReturnEarlyAfterIntermediateUpdate="false" hasEventMode="false" providesEvaluateDiscreteStates="false" />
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
    <Float64 name="v_max" valueReference="7" description="Planner joint speed limit of the leading axis" causality="parameter" variability="fixed" declaredType="rad/s:deg/s" min="1e-6" max="1000.0" start="1.5707963267948966" />
    <Float64 name="T1" valueReference="8" description="Sine profile acceleration time T1; 0 = the smallest within a_max and j_max" causality="parameter" variability="fixed" declaredType="s:ms" min="0.0" max="100.0" start="0.2" />
    <Float64 name="a_max" valueReference="9" description="Planner joint acceleration limit" causality="parameter" variability="fixed" declaredType="rad/s2:deg/s2" min="1e-6" max="10000000.0" start="15.707963267948966" />
    <Float64 name="j_max" valueReference="10" description="Planner joint jerk limit" causality="parameter" variability="fixed" declaredType="rad/s3:deg/s3" min="1e-6" max="1000000000.0" start="246.7401100272339" />
    <Float64 name="sample_interval" valueReference="11" description="Planner sampling interval (the paper's 0.01 s)" causality="parameter" variability="fixed" declaredType="s:ms" min="1e-6" max="10.0" start="0.01" />
    <Float64 name="theta_cmd" valueReference="12" description="Commanded joint angle of the plan (positive downward); its first and second time derivatives are given as output derivatives (orders 1 and 2)" causality="output" variability="continuous" initial="calculated" declaredType="rad:deg">
      <Dimension start="3" />
    </Float64>
    <Float64 name="tool_ref.x" valueReference="15" description="Tool point of the plan: forward kinematics of theta_cmd" causality="output" variability="continuous" initial="calculated" declaredType="m:mm" />
    <Float64 name="tool_ref.y" valueReference="16" description="Tool point of the plan: forward kinematics of theta_cmd" causality="output" variability="continuous" initial="calculated" declaredType="m:mm" />
    <Float64 name="tool_ref.z" valueReference="17" description="Tool point of the plan: forward kinematics of theta_cmd" causality="output" variability="continuous" initial="calculated" declaredType="m:mm" />
    <Int32 name="profile" valueReference="18" description="1 = sine, 2 = trapezoid, 3 = quintic, 4 = adams-step" causality="parameter" variability="fixed" min="1" max="4" start="1" />
    <Int32 name="substeps" valueReference="19" description="Sub-moves per move (Cartesian interpolation points; the paper's co-sim 2)" causality="parameter" variability="fixed" min="1" max="1000" start="1" />
    <Int32 name="segment" valueReference="20" description="Current program segment (1-based; 0 before the first move)" causality="output" variability="discrete" initial="calculated" />
    <Boolean name="magnet" valueReference="21" description="Electromagnet command of the plan (on from a pick node's arrival to the place node's)" causality="output" variability="discrete" initial="calculated" />
    <Boolean name="done" valueReference="22" description="The program has finished" causality="output" variability="discrete" initial="calculated" />
    <String name="program" valueReference="23" description="Program: 'gate', a TOML/JSON file path (relative paths: resources/ first), or inline TOML/JSON text" causality="parameter" variability="fixed">
      <Start value="gate" />
    </String>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="12" dependencies="" />
    <Output valueReference="15" dependencies="" />
    <Output valueReference="16" dependencies="" />
    <Output valueReference="17" dependencies="" />
    <Output valueReference="20" dependencies="" />
    <Output valueReference="21" dependencies="" />
    <Output valueReference="22" dependencies="" />
    <InitialUnknown valueReference="12" dependencies="" />
    <InitialUnknown valueReference="15" dependencies="" />
    <InitialUnknown valueReference="16" dependencies="" />
    <InitialUnknown valueReference="17" dependencies="" />
    <InitialUnknown valueReference="20" dependencies="" />
    <InitialUnknown valueReference="21" dependencies="" />
    <InitialUnknown valueReference="22" dependencies="" />
  </ModelStructure>
</fmiModelDescription>
