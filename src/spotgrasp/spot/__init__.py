"""Spot over Boston Dynamics' own SDK (bosdyn-client 5.2): the Spot backend of the `Robot`
protocol, and the simulation served as Spot's gRPC services (`spotgrasp serve-spot`). Only this
package imports bosdyn."""
