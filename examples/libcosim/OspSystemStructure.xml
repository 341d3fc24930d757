<?xml version="1.0" encoding="utf-8"?>
<!-- A two-case idle-rattle study for libcosim (the Open Simulation Platform), with no other
     model: the FMU's built-in idle excitation drives both input shafts (excitation.enabled),
     so every case is a set of initial values. Case 1 of the thesis (810 rpm, 39.4 °C) and the
     same gearbox at 900 rpm in 50 °C oil with a 150 µm 3rd-gear backlash.
     Source: the FMU that scripts/setup.sh builds (with fmu-build) into target/fmu.
     Run:  libcosimpy's CosimExecution.from_osp_config_file("examples/libcosim/OspSystemStructure.xml"),
           or the cosim CLI (not tried here): cosim run examples/libcosim/OspSystemStructure.xml -d 1
     Checked by tests/python/test_fmu_libcosim.py (the runs equal fmpy's, bit for bit). -->
<OspSystemStructure xmlns="http://opensimulationplatform.com/MSMI/OSPSystemStructure" version="0.1">
    <StartTime>0.0</StartTime>
    <BaseStepSize>1e-4</BaseStepSize>
    <Algorithm>fixedStep</Algorithm>
    <Simulators>
        <Simulator name="case1" source="../../target/fmu/IdleRattle.fmu" stepSize="1e-4">
            <InitialValues>
                <InitialValue variable="excitation.enabled">
                    <Boolean value="true"/>
                </InitialValue>
                <InitialValue variable="oil_temperature">
                    <Real value="39.4"/>
                </InitialValue>
            </InitialValues>
        </Simulator>
        <Simulator name="warm" source="../../target/fmu/IdleRattle.fmu" stepSize="1e-4">
            <InitialValues>
                <InitialValue variable="excitation.enabled">
                    <Boolean value="true"/>
                </InitialValue>
                <InitialValue variable="excitation.mean_speed">
                    <Real value="94.24777960769379"/>
                </InitialValue>
                <InitialValue variable="oil_temperature">
                    <Real value="50.0"/>
                </InitialValue>
                <InitialValue variable="mesh[3].backlash">
                    <Real value="150e-6"/>
                </InitialValue>
            </InitialValues>
        </Simulator>
    </Simulators>
</OspSystemStructure>
