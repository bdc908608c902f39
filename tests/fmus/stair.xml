<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="Stair" guid="{8c4e810f-3df3-4a00-8276-176fa3c9f000}" numberOfEventIndicators="0">
 <CoSimulation modelIdentifier="Stair" canHandleVariableCommunicationStepSize="true"/>
 <UnitDefinitions>
  <Unit name="m"><BaseUnit m="1"/></Unit>
 </UnitDefinitions>
 <DefaultExperiment startTime="0" stopTime="10" stepSize="0.001"/>
 <ModelVariables>
  <ScalarVariable name="counter" valueReference="0" causality="output" variability="discrete" initial="exact"><Integer start="1"/></ScalarVariable>
  <ScalarVariable name="last" valueReference="1" causality="parameter" variability="fixed" initial="exact"><Integer start="10"/></ScalarVariable>
  <ScalarVariable name="level" valueReference="2" causality="output" variability="discrete" initial="calculated"><Real unit="m"/></ScalarVariable>
 </ModelVariables>
 <ModelStructure>
  <Outputs>
   <Unknown index="1" dependencies=""/>
   <Unknown index="3" dependencies=""/>
  </Outputs>
  <InitialUnknowns>
   <Unknown index="3" dependencies=""/>
  </InitialUnknowns>
 </ModelStructure>
</fmiModelDescription>
