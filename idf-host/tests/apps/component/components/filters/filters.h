#pragma once
double filters_smooth(double previous, double sample);
