"""The plugins tier needs Mitsuba: libLLVM located and the project's plugins registered before any test imports it."""
import mitsuba_ir

mitsuba_ir.register()
