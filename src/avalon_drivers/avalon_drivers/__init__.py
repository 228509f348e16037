"""Drivers: NMEA GPS/wind, IMU, AIS, Pololu Maestro servos over pyserial URLs."""
