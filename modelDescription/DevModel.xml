<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="DevOscillator" guid="{cce8fac6-9756-ab98-3c53-a7d666bf6c62}" description="Development model of the deltafmu FMI layer: a damped spring-mass system driven through its spring anchor u." author="deltafmu" version="1.0" generationTool="deltafmu 0.1.0" variableNamingConvention="structured" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="DevOscillator" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="true" maxOutputDerivativeOrder="1" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false" />
  <UnitDefinitions>
    <Unit name="kg">
      <BaseUnit kg="1" />
      <DisplayUnit name="g" factor="1000" offset="0" />
    </Unit>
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
    <Unit name="N/m">
      <BaseUnit kg="1" s="-2" />
    </Unit>
    <Unit name="N.s/m">
      <BaseUnit kg="1" s="-1" />
    </Unit>
    <Unit name="s">
      <BaseUnit s="1" />
      <DisplayUnit name="ms" factor="1000" offset="0" />
    </Unit>
  </UnitDefinitions>
  <LogCategories>
    <Category name="logStatusError" description="Errors: illegal call sequences, refused values, failed steps (always on)" />
    <Category name="logStatusWarning" description="Warnings" />
    <Category name="logCalls" description="Every FMI function call, by name" />
    <Category name="logModel" description="Model messages" />
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="10" tolerance="0.000001" stepSize="0.01" />
  <ModelVariables>
    <ScalarVariable name="m" valueReference="0" description="Mass" causality="parameter" variability="fixed">
      <Real unit="kg" min="0.000001" max="1000000" start="1" />
    </ScalarVariable>
    <ScalarVariable name="k" valueReference="1" description="Spring stiffness" causality="parameter" variability="fixed">
      <Real unit="N/m" min="0" max="1000000000" start="100" />
    </ScalarVariable>
    <ScalarVariable name="c" valueReference="2" description="Viscous damping (tunable)" causality="parameter" variability="tunable">
      <Real unit="N.s/m" min="0" max="1000000000" start="2" />
    </ScalarVariable>
    <ScalarVariable name="x0" valueReference="3" description="Initial position" causality="parameter" variability="fixed">
      <Real unit="m" displayUnit="mm" min="-10" max="10" start="0" />
    </ScalarVariable>
    <ScalarVariable name="x_limit" valueReference="4" description="Steps ending with |x| beyond this are discarded" causality="parameter" variability="fixed">
      <Real unit="m" displayUnit="mm" min="0" start="100" />
    </ScalarVariable>
    <ScalarVariable name="u" valueReference="5" description="Spring anchor position (ramps with its input derivative)" causality="input" variability="continuous">
      <Real unit="m" displayUnit="mm" min="-10" max="10" start="0" />
    </ScalarVariable>
    <ScalarVariable name="x" valueReference="6" description="Position" causality="output" variability="continuous">
      <Real unit="m" displayUnit="mm" />
    </ScalarVariable>
    <ScalarVariable name="v" valueReference="7" description="Velocity" causality="output" variability="continuous">
      <Real unit="m/s" displayUnit="mm/s" />
    </ScalarVariable>
    <ScalarVariable name="a" valueReference="8" description="Acceleration" causality="output" variability="continuous">
      <Real unit="m/s2" />
    </ScalarVariable>
    <ScalarVariable name="substeps" valueReference="10" description="RK4 sub-steps per communication step" causality="parameter" variability="fixed">
      <Integer min="1" max="100000" start="10" />
    </ScalarVariable>
    <ScalarVariable name="steps" valueReference="11" description="Completed communication steps" causality="output" variability="discrete">
      <Integer />
    </ScalarVariable>
    <ScalarVariable name="frozen" valueReference="12" description="Hold the state still (tunable)" causality="parameter" variability="tunable">
      <Boolean start="false" />
    </ScalarVariable>
    <ScalarVariable name="moving" valueReference="13" description="|v| &gt; 1e-9 m/s" causality="output" variability="discrete">
      <Boolean />
    </ScalarVariable>
    <ScalarVariable name="label" valueReference="14" description="Free text, echoed back" causality="parameter" variability="fixed">
      <String start="dev" />
    </ScalarVariable>
    <ScalarVariable name="time_constant" valueReference="9" description="Decay time 2m/c of the free oscillation (inf if c = 0)" causality="calculatedParameter" variability="fixed">
      <Real unit="s" />
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="7" dependencies="" />
      <Unknown index="8" dependencies="" />
      <Unknown index="9" dependencies="6" />
      <Unknown index="11" dependencies="" />
      <Unknown index="13" dependencies="" />
    </Outputs>
    <InitialUnknowns>
      <Unknown index="7" />
      <Unknown index="8" />
      <Unknown index="9" />
      <Unknown index="11" />
      <Unknown index="13" />
      <Unknown index="15" />
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
