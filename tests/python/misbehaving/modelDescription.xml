<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="misbehave" guid="{5b0c6f1e-1d2a-4c3b-9e8f-7a6b5c4d3e2f}"
  description="A valid FMU that segfaults, aborts, hangs or exits in fmi2DoStep at fault_time"
  generationTool="cosim tests" variableNamingConvention="flat" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="misbehave" canHandleVariableCommunicationStepSize="true"
    canGetAndSetFMUstate="true" canSerializeFMUstate="true"/>
  <UnitDefinitions>
    <Unit name="s"><BaseUnit s="1"/></Unit>
  </UnitDefinitions>
  <DefaultExperiment startTime="0" stopTime="2" stepSize="0.01"/>
  <ModelVariables>
    <ScalarVariable name="fault" valueReference="0" causality="parameter" variability="fixed"
      description="0 none, 1 segfault, 2 abort, 3 hang, 4 exit(3), 5 segfault once ($MISBEHAVE_ONCE)">
      <Integer start="0"/>
    </ScalarVariable>
    <ScalarVariable name="fault_time" valueReference="1" causality="parameter" variability="fixed"
      description="The communication point from which fmi2DoStep misbehaves">
      <Real start="1" unit="s"/>
    </ScalarVariable>
    <ScalarVariable name="delay" valueReference="2" causality="parameter" variability="fixed"
      description="Wall time waited before the fault">
      <Real start="0" unit="s"/>
    </ScalarVariable>
    <ScalarVariable name="y" valueReference="3" causality="output" variability="continuous" initial="exact"
      description="The time at the end of the last step, as the sum of the steps">
      <Real start="0" unit="s"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="4" dependencies=""/>
    </Outputs>
  </ModelStructure>
</fmiModelDescription>
