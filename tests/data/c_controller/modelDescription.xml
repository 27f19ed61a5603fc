<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="CPaperLaw" guid="{3c0c2b9e-5f0a-4a3c-9d1e-flapfoil-c-law}"
    description="The paper's pitch law in C: theta = w atan((hv - arm pv) / U)" generationTool="gcc (flapfoil test)"
    variableNamingConvention="flat" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="CPaperLaw" canHandleVariableCommunicationStepSize="true" canGetAndSetFMUstate="true"
      canSerializeFMUstate="true" needsExecutionTool="false"/>
  <UnitDefinitions>
    <Unit name="1"/>
    <Unit name="m"><BaseUnit m="1"/></Unit>
    <Unit name="m/s"><BaseUnit m="1" s="-1"/></Unit>
    <Unit name="rad"><BaseUnit rad="1"/></Unit>
    <Unit name="rad/s"><BaseUnit rad="1" s="-1"/></Unit>
  </UnitDefinitions>
  <DefaultExperiment startTime="0" stopTime="10" stepSize="0.05"/>
  <ModelVariables>
    <ScalarVariable name="w" valueReference="0" causality="parameter" variability="fixed" description="feathering"><Real start="0.5" unit="1"/></ScalarVariable>
    <ScalarVariable name="arm" valueReference="1" causality="parameter" variability="fixed" description="wing arm x_w - x_r"><Real start="0" unit="m"/></ScalarVariable>
    <ScalarVariable name="hv" valueReference="2" causality="input" variability="continuous" description="heave rate"><Real start="0" unit="m/s"/></ScalarVariable>
    <ScalarVariable name="pv" valueReference="3" causality="input" variability="continuous" description="pitch rate"><Real start="0" unit="rad/s"/></ScalarVariable>
    <ScalarVariable name="U" valueReference="4" causality="input" variability="continuous" description="ship speed"><Real start="1" unit="m/s"/></ScalarVariable>
    <ScalarVariable name="theta_cmd" valueReference="5" causality="output" variability="continuous" initial="calculated" description="wing self-pitch command"><Real unit="rad"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs><Unknown index="6" dependencies="3 4 5" dependenciesKind="dependent dependent dependent"/></Outputs>
    <InitialUnknowns><Unknown index="6"/></InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
