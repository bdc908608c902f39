<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="Vdp" guid="{5c7a3a2e-0b0e-4b8e-9d49-8a9d7c6b0002}" numberOfEventIndicators="0">
 <CoSimulation modelIdentifier="Vdp" canHandleVariableCommunicationStepSize="true"/>
 <DefaultExperiment startTime="0" stopTime="20" stepSize="0.01"/>
 <ModelVariables>
  <ScalarVariable name="x0" valueReference="0" causality="output" variability="continuous" initial="exact" description="the first state"><Real start="2"/></ScalarVariable>
  <ScalarVariable name="der(x0)" valueReference="4" causality="local" variability="continuous" initial="calculated"><Real derivative="1"/></ScalarVariable>
  <ScalarVariable name="x1" valueReference="1" causality="output" variability="continuous" initial="exact" description="the second state"><Real start="0"/></ScalarVariable>
  <ScalarVariable name="der(x1)" valueReference="5" causality="local" variability="continuous" initial="calculated"><Real derivative="3"/></ScalarVariable>
  <ScalarVariable name="mu" valueReference="2" causality="parameter" variability="fixed" initial="exact"><Real start="1"/></ScalarVariable>
 </ModelVariables>
 <ModelStructure>
  <Outputs>
   <Unknown index="1"/>
   <Unknown index="3"/>
  </Outputs>
  <Derivatives>
   <Unknown index="2"/>
   <Unknown index="4"/>
  </Derivatives>
  <InitialUnknowns>
   <Unknown index="2"/>
   <Unknown index="4"/>
  </InitialUnknowns>
 </ModelStructure>
</fmiModelDescription>
