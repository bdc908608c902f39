<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="Ball" guid="{5c7a3a2e-0b0e-4b8e-9d49-8a9d7c6b0001}" numberOfEventIndicators="0">
 <CoSimulation modelIdentifier="Ball" canHandleVariableCommunicationStepSize="true"/>
 <UnitDefinitions>
  <Unit name="m"><BaseUnit m="1"/></Unit>
  <Unit name="m/s"><BaseUnit m="1" s="-1"/></Unit>
  <Unit name="m/s2"><BaseUnit m="1" s="-2"/></Unit>
 </UnitDefinitions>
 <TypeDefinitions>
  <SimpleType name="Position"><Real quantity="Position" unit="m" min="-10" max="10" nominal="1"/></SimpleType>
  <SimpleType name="Velocity"><Real quantity="Velocity" unit="m/s"/></SimpleType>
  <SimpleType name="Acceleration"><Real quantity="Acceleration" unit="m/s2"/></SimpleType>
 </TypeDefinitions>
 <DefaultExperiment startTime="0" stopTime="3" stepSize="0.001"/>
 <ModelVariables>
  <ScalarVariable name="h" valueReference="0" causality="output" variability="continuous" initial="exact" description="Height"><Real declaredType="Position" start="1"/></ScalarVariable>
  <ScalarVariable name="der(h)" valueReference="4" causality="local" variability="continuous" initial="calculated"><Real declaredType="Velocity" derivative="1"/></ScalarVariable>
  <ScalarVariable name="v" valueReference="1" causality="output" variability="continuous" initial="exact" description="Velocity"><Real declaredType="Velocity" start="0"/></ScalarVariable>
  <ScalarVariable name="der(v)" valueReference="5" causality="local" variability="continuous" initial="calculated"><Real declaredType="Acceleration" derivative="3"/></ScalarVariable>
  <ScalarVariable name="g" valueReference="2" causality="parameter" variability="fixed" initial="exact"><Real declaredType="Acceleration" start="-9.81"/></ScalarVariable>
  <ScalarVariable name="e" valueReference="3" causality="parameter" variability="tunable" initial="exact" description="Coefficient of restitution"><Real min="0.5" max="1" start="0.7"/></ScalarVariable>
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
