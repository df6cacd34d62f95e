"""Files from outside rins: logged trajectories (``trajectory_file``, the scenario's
``trajectory.file``) and recorded IMU streams in the import layouts of ``rins mechanize``
(``imu_record``). Everything they return is SI, ENU, rins's body frame (docs/conventions.md);
every problem with a file is a one-line ``ScenarioError`` naming the file, row and column.
``hdf5`` is the guarded reader every HDF5 file rins reads goes through (its own one-line
``HDF5FormatError``)."""
