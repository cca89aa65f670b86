<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="DeltaPlanner" guid="{f5edb331-6cac-2858-f7a4-bec80615582c}" description="Delta parallel robot joint trajectory planner (the part Simulink plays in the paper): a Cartesian program planned in joint space with the sine-modified, trapezoid, quintic or Adams STEP profile; joint commands with their first and second derivatives, and the electromagnet, SI units." author="deltafmu" version="0.1.0" generationTool="deltafmu 0.1.0" variableNamingConvention="structured" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="DeltaPlanner" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" maxOutputDerivativeOrder="2" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false" />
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
    <ScalarVariable name="v_max" valueReference="6" description="Planner joint speed limit of the leading axis" causality="parameter" variability="fixed">
      <Real unit="rad/s" displayUnit="deg/s" min="0.000001" max="1000" start="1.5707963267948966" />
    </ScalarVariable>
    <ScalarVariable name="T1" valueReference="7" description="Sine profile acceleration time T1; 0 = the smallest within a_max and j_max" causality="parameter" variability="fixed">
      <Real unit="s" displayUnit="ms" min="0" max="100" start="0.2" />
    </ScalarVariable>
    <ScalarVariable name="a_max" valueReference="8" description="Planner joint acceleration limit" causality="parameter" variability="fixed">
      <Real unit="rad/s2" displayUnit="deg/s2" min="0.000001" max="10000000" start="15.707963267948966" />
    </ScalarVariable>
    <ScalarVariable name="j_max" valueReference="9" description="Planner joint jerk limit" causality="parameter" variability="fixed">
      <Real unit="rad/s3" displayUnit="deg/s3" min="0.000001" max="1000000000" start="246.7401100272339" />
    </ScalarVariable>
    <ScalarVariable name="sample_interval" valueReference="10" description="Planner sampling interval (the paper&apos;s 0.01 s)" causality="parameter" variability="fixed">
      <Real unit="s" displayUnit="ms" min="0.000001" max="10" start="0.01" />
    </ScalarVariable>
    <ScalarVariable name="theta_cmd[1]" valueReference="11" description="Commanded joint angle of the plan (positive downward); its first and second time derivatives are given as output derivatives (orders 1 and 2)" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad" displayUnit="deg" />
    </ScalarVariable>
    <ScalarVariable name="theta_cmd[2]" valueReference="12" description="Commanded joint angle of the plan (positive downward); its first and second time derivatives are given as output derivatives (orders 1 and 2)" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad" displayUnit="deg" />
    </ScalarVariable>
    <ScalarVariable name="theta_cmd[3]" valueReference="13" description="Commanded joint angle of the plan (positive downward); its first and second time derivatives are given as output derivatives (orders 1 and 2)" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad" displayUnit="deg" />
    </ScalarVariable>
    <ScalarVariable name="tool_ref.x" valueReference="14" description="Tool point of the plan: forward kinematics of theta_cmd" causality="output" variability="continuous" initial="calculated">
      <Real unit="m" displayUnit="mm" />
    </ScalarVariable>
    <ScalarVariable name="tool_ref.y" valueReference="15" description="Tool point of the plan: forward kinematics of theta_cmd" causality="output" variability="continuous" initial="calculated">
      <Real unit="m" displayUnit="mm" />
    </ScalarVariable>
    <ScalarVariable name="tool_ref.z" valueReference="16" description="Tool point of the plan: forward kinematics of theta_cmd" causality="output" variability="continuous" initial="calculated">
      <Real unit="m" displayUnit="mm" />
    </ScalarVariable>
    <ScalarVariable name="profile" valueReference="17" description="1 = sine, 2 = trapezoid, 3 = quintic, 4 = adams-step" causality="parameter" variability="fixed">
      <Integer min="1" max="4" start="1" />
    </ScalarVariable>
    <ScalarVariable name="substeps" valueReference="18" description="Sub-moves per move (Cartesian interpolation points; the paper&apos;s co-sim 2)" causality="parameter" variability="fixed">
      <Integer min="1" max="1000" start="1" />
    </ScalarVariable>
    <ScalarVariable name="segment" valueReference="19" description="Current program segment (1-based; 0 before the first move)" causality="output" variability="discrete" initial="calculated">
      <Integer />
    </ScalarVariable>
    <ScalarVariable name="magnet" valueReference="20" description="Electromagnet command of the plan (on from a pick node&apos;s arrival to the place node&apos;s)" causality="output" variability="discrete" initial="calculated">
      <Boolean />
    </ScalarVariable>
    <ScalarVariable name="done" valueReference="21" description="The program has finished" causality="output" variability="discrete" initial="calculated">
      <Boolean />
    </ScalarVariable>
    <ScalarVariable name="program" valueReference="22" description="Program: &apos;gate&apos;, a TOML/JSON file path (relative paths: resources/ first), or inline TOML/JSON text" causality="parameter" variability="fixed">
      <String start="gate" />
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="12" dependencies="" />
      <Unknown index="13" dependencies="" />
      <Unknown index="14" dependencies="" />
      <Unknown index="15" dependencies="" />
      <Unknown index="16" dependencies="" />
      <Unknown index="17" dependencies="" />
      <Unknown index="20" dependencies="" />
      <Unknown index="21" dependencies="" />
      <Unknown index="22" dependencies="" />
    </Outputs>
    <InitialUnknowns>
      <Unknown index="12" />
      <Unknown index="13" />
      <Unknown index="14" />
      <Unknown index="15" />
      <Unknown index="16" />
      <Unknown index="17" />
      <Unknown index="20" />
      <Unknown index="21" />
      <Unknown index="22" />
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
