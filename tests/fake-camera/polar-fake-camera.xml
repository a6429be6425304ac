<?xml version="1.0" encoding="utf-8"?>
<!--
  GenICam description of polar-fake-camera: a GigE Vision camera with a Sony IMX250MZR
  polarization sensor (2448 x 2048, 2x2 polarizer mosaic), served by Aravis'
  ArvGvFakeCamera on loopback.

  Register map. ArvGvFakeCamera interprets a fixed set of addresses itself (it sizes the
  payload from Width/Height/PixelFormat, paces frames from the frame period, starts and
  stops on the acquisition register, hands exposure and gain to the fill callback); those
  features must live exactly there:
    0x0100 Width            0x0104 Height          0x0110 gain (centi-dB here)
    0x0114 gain mode        0x0118 SensorHeight    0x011c SensorWidth
    0x0120 exposure (us)    0x0124 acquisition     0x0128 PixelFormat
    0x012c AcquisitionMode  0x0130 OffsetX         0x0134 OffsetY
    0x0138 frame period (us)
    0x0300 TriggerMode
  (ArvGvFakeCamera also reads 0x0304 and 0x030c, its trigger source and software trigger:
  polar-fake-camera keeps 0x0304 at 1 and writes 0x030c itself when a triggered frame is
  due; no feature maps them.)
  GigE Vision bootstrap registers (standard addresses) give the identity and transport
  features. Everything else sits in 0x8000.. which the fake camera stores but ignores;
  polar-fake-camera's fill callback reads ReverseX/ReverseY there and publishes the
  sensor temperature and the index of the last rendered frame there; its trigger thread
  reads the trigger registers and serves the PTP ones there:
    0x8300 TriggerSource    0x8304 TriggerActivation  0x8308 TriggerDelay (us)
    0x830c TriggerSoftware
    0x8400 PtpEnable = GevIEEE1588          0x8404 PtpStatus = GevIEEE1588Status (latched)
    0x8408 PtpOffsetFromMaster (latched)    0x840c PtpDataSetLatch
  Keep in sync with tests/fake-camera/register_map.h.
-->
<RegisterDescription
    ModelName="PolarFakeIMX250MZR"
    VendorName="polard"
    ToolTip="Fake IMX250MZR polarization camera (polard test fixture)"
    StandardNameSpace="None"
    SchemaMajorVersion="1"
    SchemaMinorVersion="1"
    SchemaSubMinorVersion="0"
    MajorVersion="1"
    MinorVersion="0"
    SubMinorVersion="0"
    ProductGuid="5c0e7b52-3f0a-4d7e-9a51-8f2b1c6d0a01"
    VersionGuid="5c0e7b52-3f0a-4d7e-9a51-8f2b1c6d0a02"
    xmlns="http://www.genicam.org/GenApi/Version_1_1"
    xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
    xsi:schemaLocation="http://www.genicam.org/GenApi/Version_1_1 GenApiSchema_Version_1_1.xsd">

  <Category Name="Root" NameSpace="Standard">
    <pFeature>DeviceControl</pFeature>
    <pFeature>ImageFormatControl</pFeature>
    <pFeature>AcquisitionControl</pFeature>
    <pFeature>AnalogControl</pFeature>
    <pFeature>TransportLayerControl</pFeature>
    <pFeature>PolarFakeControl</pFeature>
  </Category>

  <!-- ================================================================ Device control -->

  <Category Name="DeviceControl" NameSpace="Standard">
    <pFeature>DeviceVendorName</pFeature>
    <pFeature>DeviceModelName</pFeature>
    <pFeature>DeviceManufacturerInfo</pFeature>
    <pFeature>DeviceVersion</pFeature>
    <pFeature>DeviceFirmwareVersion</pFeature>
    <pFeature>DeviceSerialNumber</pFeature>
    <pFeature>DeviceID</pFeature>
    <pFeature>DeviceUserID</pFeature>
    <pFeature>DeviceSensorName</pFeature>
    <pFeature>DeviceTemperature</pFeature>
  </Category>

  <!-- The bootstrap's manufacturer/model stay "Aravis"/"Fake" (discovery names the device
       Aravis-Fake-<serial>); the GenICam identity describes the simulated camera. -->
  <StringReg Name="DeviceVendorName" NameSpace="Standard">
    <ToolTip>Name of the manufacturer of the device.</ToolTip>
    <Address>0x8000</Address>
    <Length>32</Length>
    <AccessMode>RO</AccessMode>
    <pPort>Device</pPort>
  </StringReg>

  <StringReg Name="DeviceModelName" NameSpace="Standard">
    <ToolTip>Model of the device.</ToolTip>
    <Address>0x8020</Address>
    <Length>32</Length>
    <AccessMode>RO</AccessMode>
    <pPort>Device</pPort>
  </StringReg>

  <StringReg Name="DeviceFirmwareVersion" NameSpace="Standard">
    <ToolTip>Version of the software serving the device.</ToolTip>
    <Address>0x8040</Address>
    <Length>32</Length>
    <AccessMode>RO</AccessMode>
    <pPort>Device</pPort>
  </StringReg>

  <StringReg Name="DeviceSensorName" NameSpace="Custom">
    <ToolTip>Image sensor of the simulated camera.</ToolTip>
    <Address>0x8060</Address>
    <Length>32</Length>
    <AccessMode>RO</AccessMode>
    <pPort>Device</pPort>
  </StringReg>

  <StringReg Name="DeviceManufacturerInfo" NameSpace="Standard">
    <ToolTip>Manufacturer information (GigE Vision bootstrap).</ToolTip>
    <Address>0xa8</Address>
    <Length>48</Length>
    <AccessMode>RO</AccessMode>
    <pPort>Device</pPort>
  </StringReg>

  <StringReg Name="DeviceVersion" NameSpace="Standard">
    <ToolTip>Version of the device (GigE Vision bootstrap).</ToolTip>
    <Address>0x88</Address>
    <Length>32</Length>
    <AccessMode>RO</AccessMode>
    <pPort>Device</pPort>
  </StringReg>

  <StringReg Name="DeviceSerialNumber" NameSpace="Standard">
    <ToolTip>Serial number of the device (the --serial option).</ToolTip>
    <Address>0xd8</Address>
    <Length>16</Length>
    <AccessMode>RO</AccessMode>
    <pPort>Device</pPort>
  </StringReg>

  <StringReg Name="DeviceID" NameSpace="Standard">
    <ToolTip>Same as DeviceSerialNumber (older SFNC name).</ToolTip>
    <Address>0xd8</Address>
    <Length>16</Length>
    <AccessMode>RO</AccessMode>
    <pPort>Device</pPort>
  </StringReg>

  <StringReg Name="DeviceUserID" NameSpace="Standard">
    <ToolTip>User-programmable device name.</ToolTip>
    <Address>0xe8</Address>
    <Length>16</Length>
    <AccessMode>RW</AccessMode>
    <pPort>Device</pPort>
  </StringReg>

  <Float Name="DeviceTemperature" NameSpace="Standard">
    <ToolTip>Sensor temperature in degrees Celsius (warms up while streaming).</ToolTip>
    <pValue>DeviceTemperatureConverter</pValue>
    <Unit>C</Unit>
  </Float>

  <Converter Name="DeviceTemperatureConverter" NameSpace="Custom">
    <FormulaTo>FROM * 1000</FormulaTo>
    <FormulaFrom>TO / 1000</FormulaFrom>
    <pValue>DeviceTemperatureRegister</pValue>
  </Converter>

  <IntReg Name="DeviceTemperatureRegister" NameSpace="Custom">
    <ToolTip>Temperature in milli-degrees Celsius.</ToolTip>
    <Visibility>Invisible</Visibility>
    <Address>0x8108</Address>
    <Length>4</Length>
    <AccessMode>RO</AccessMode>
    <pPort>Device</pPort>
    <Sign>Signed</Sign>
    <Endianess>BigEndian</Endianess>
  </IntReg>

  <!-- ========================================================== Image format control -->

  <Category Name="ImageFormatControl" NameSpace="Standard">
    <pFeature>SensorWidth</pFeature>
    <pFeature>SensorHeight</pFeature>
    <pFeature>WidthMax</pFeature>
    <pFeature>HeightMax</pFeature>
    <pFeature>Width</pFeature>
    <pFeature>Height</pFeature>
    <pFeature>OffsetX</pFeature>
    <pFeature>OffsetY</pFeature>
    <pFeature>ReverseX</pFeature>
    <pFeature>ReverseY</pFeature>
    <pFeature>PixelFormat</pFeature>
    <pFeature>PixelSize</pFeature>
  </Category>

  <Integer Name="SensorWidth" NameSpace="Standard">
    <ToolTip>Effective width of the sensor in pixels.</ToolTip>
    <pValue>SensorWidthRegister</pValue>
  </Integer>

  <IntReg Name="SensorWidthRegister" NameSpace="Custom">
    <Visibility>Invisible</Visibility>
    <Address>0x11c</Address>
    <Length>4</Length>
    <AccessMode>RO</AccessMode>
    <pPort>Device</pPort>
    <Sign>Unsigned</Sign>
    <Endianess>BigEndian</Endianess>
  </IntReg>

  <Integer Name="SensorHeight" NameSpace="Standard">
    <ToolTip>Effective height of the sensor in pixels.</ToolTip>
    <pValue>SensorHeightRegister</pValue>
  </Integer>

  <IntReg Name="SensorHeightRegister" NameSpace="Custom">
    <Visibility>Invisible</Visibility>
    <Address>0x118</Address>
    <Length>4</Length>
    <AccessMode>RO</AccessMode>
    <pPort>Device</pPort>
    <Sign>Unsigned</Sign>
    <Endianess>BigEndian</Endianess>
  </IntReg>

  <Integer Name="WidthMax" NameSpace="Standard">
    <ToolTip>Largest Width at the current OffsetX.</ToolTip>
    <pValue>WidthMaxFormula</pValue>
  </Integer>

  <IntSwissKnife Name="WidthMaxFormula" NameSpace="Custom">
    <pVariable Name="SW">SensorWidth</pVariable>
    <pVariable Name="OX">OffsetXRegister</pVariable>
    <!-- largest multiple of 4 that fits right of OffsetX -->
    <Formula>((SW - OX) / 4) * 4</Formula>
  </IntSwissKnife>

  <Integer Name="HeightMax" NameSpace="Standard">
    <ToolTip>Largest Height at the current OffsetY.</ToolTip>
    <pValue>HeightMaxFormula</pValue>
  </Integer>

  <IntSwissKnife Name="HeightMaxFormula" NameSpace="Custom">
    <pVariable Name="SH">SensorHeight</pVariable>
    <pVariable Name="OY">OffsetYRegister</pVariable>
    <Formula>((SH - OY) / 2) * 2</Formula>
  </IntSwissKnife>

  <!-- Width is a multiple of 4 and Height of 2 so that every packed format fills whole
       bytes (ArvGvFakeCamera sizes the payload as Width*Height*bpp/8, rounding down). -->
  <Integer Name="Width" NameSpace="Standard">
    <ToolTip>Width of the delivered image in pixels.</ToolTip>
    <pIsLocked>TLParamsLocked</pIsLocked>
    <pValue>WidthRegister</pValue>
    <Min>16</Min>
    <pMax>WidthMax</pMax>
    <Inc>4</Inc>
  </Integer>

  <IntReg Name="WidthRegister" NameSpace="Custom">
    <Visibility>Invisible</Visibility>
    <Address>0x100</Address>
    <Length>4</Length>
    <AccessMode>RW</AccessMode>
    <pPort>Device</pPort>
    <Sign>Unsigned</Sign>
    <Endianess>BigEndian</Endianess>
  </IntReg>

  <Integer Name="Height" NameSpace="Standard">
    <ToolTip>Height of the delivered image in pixels.</ToolTip>
    <pIsLocked>TLParamsLocked</pIsLocked>
    <pValue>HeightRegister</pValue>
    <Min>2</Min>
    <pMax>HeightMax</pMax>
    <Inc>2</Inc>
  </Integer>

  <IntReg Name="HeightRegister" NameSpace="Custom">
    <Visibility>Invisible</Visibility>
    <Address>0x104</Address>
    <Length>4</Length>
    <AccessMode>RW</AccessMode>
    <pPort>Device</pPort>
    <Sign>Unsigned</Sign>
    <Endianess>BigEndian</Endianess>
  </IntReg>

  <!-- Offsets step by one pixel: an odd offset shifts the polarizer mosaic's phase. -->
  <Integer Name="OffsetX" NameSpace="Standard">
    <ToolTip>Horizontal offset of the window from the sensor origin, in pixels.</ToolTip>
    <pIsLocked>TLParamsLocked</pIsLocked>
    <pValue>OffsetXRegister</pValue>
    <Min>0</Min>
    <pMax>OffsetXMax</pMax>
    <Inc>1</Inc>
  </Integer>

  <IntSwissKnife Name="OffsetXMax" NameSpace="Custom">
    <pVariable Name="SW">SensorWidth</pVariable>
    <pVariable Name="W">WidthRegister</pVariable>
    <Formula>SW - W</Formula>
  </IntSwissKnife>

  <IntReg Name="OffsetXRegister" NameSpace="Custom">
    <Visibility>Invisible</Visibility>
    <Address>0x130</Address>
    <Length>4</Length>
    <AccessMode>RW</AccessMode>
    <pPort>Device</pPort>
    <Sign>Unsigned</Sign>
    <Endianess>BigEndian</Endianess>
  </IntReg>

  <Integer Name="OffsetY" NameSpace="Standard">
    <ToolTip>Vertical offset of the window from the sensor origin, in pixels.</ToolTip>
    <pIsLocked>TLParamsLocked</pIsLocked>
    <pValue>OffsetYRegister</pValue>
    <Min>0</Min>
    <pMax>OffsetYMax</pMax>
    <Inc>1</Inc>
  </Integer>

  <IntSwissKnife Name="OffsetYMax" NameSpace="Custom">
    <pVariable Name="SH">SensorHeight</pVariable>
    <pVariable Name="H">HeightRegister</pVariable>
    <Formula>SH - H</Formula>
  </IntSwissKnife>

  <IntReg Name="OffsetYRegister" NameSpace="Custom">
    <Visibility>Invisible</Visibility>
    <Address>0x134</Address>
    <Length>4</Length>
    <AccessMode>RW</AccessMode>
    <pPort>Device</pPort>
    <Sign>Unsigned</Sign>
    <Endianess>BigEndian</Endianess>
  </IntReg>

  <Boolean Name="ReverseX" NameSpace="Standard">
    <ToolTip>Mirror the delivered image horizontally (the window's last column first).</ToolTip>
    <pIsLocked>TLParamsLocked</pIsLocked>
    <pValue>ReverseXRegister</pValue>
    <OnValue>1</OnValue>
    <OffValue>0</OffValue>
  </Boolean>

  <IntReg Name="ReverseXRegister" NameSpace="Custom">
    <Visibility>Invisible</Visibility>
    <Address>0x8100</Address>
    <Length>4</Length>
    <AccessMode>RW</AccessMode>
    <pPort>Device</pPort>
    <Sign>Unsigned</Sign>
    <Endianess>BigEndian</Endianess>
  </IntReg>

  <Boolean Name="ReverseY" NameSpace="Standard">
    <ToolTip>Mirror the delivered image vertically (the window's last row first).</ToolTip>
    <pIsLocked>TLParamsLocked</pIsLocked>
    <pValue>ReverseYRegister</pValue>
    <OnValue>1</OnValue>
    <OffValue>0</OffValue>
  </Boolean>

  <IntReg Name="ReverseYRegister" NameSpace="Custom">
    <Visibility>Invisible</Visibility>
    <Address>0x8104</Address>
    <Length>4</Length>
    <AccessMode>RW</AccessMode>
    <pPort>Device</pPort>
    <Sign>Unsigned</Sign>
    <Endianess>BigEndian</Endianess>
  </IntReg>

  <!-- PFNC codes; the Polarize* entries are LUCID-style vendor codes (bit 31 set over the
       matching Mono code, bits 16..23 still the bits per pixel, which the fake camera's
       payload size relies on). Same bytes as their Mono counterparts. -->
  <Enumeration Name="PixelFormat" NameSpace="Standard">
    <ToolTip>Format of the pixels delivered by the device.</ToolTip>
    <pIsLocked>TLParamsLocked</pIsLocked>
    <EnumEntry Name="Mono8" NameSpace="Standard">
      <Value>17301505</Value>
    </EnumEntry>
    <EnumEntry Name="Mono10" NameSpace="Standard">
      <Value>17825795</Value>
    </EnumEntry>
    <EnumEntry Name="Mono10p" NameSpace="Standard">
      <Value>17432646</Value>
    </EnumEntry>
    <EnumEntry Name="Mono12" NameSpace="Standard">
      <Value>17825797</Value>
    </EnumEntry>
    <EnumEntry Name="Mono12p" NameSpace="Standard">
      <Value>17563719</Value>
    </EnumEntry>
    <EnumEntry Name="Mono12Packed" NameSpace="Standard">
      <Value>17563654</Value>
    </EnumEntry>
    <EnumEntry Name="Mono16" NameSpace="Standard">
      <Value>17825799</Value>
    </EnumEntry>
    <EnumEntry Name="PolarizeMono8" NameSpace="Custom">
      <Value>2164785153</Value>
    </EnumEntry>
    <EnumEntry Name="PolarizeMono12" NameSpace="Custom">
      <Value>2165309445</Value>
    </EnumEntry>
    <EnumEntry Name="PolarizeMono12p" NameSpace="Custom">
      <Value>2165047367</Value>
    </EnumEntry>
    <EnumEntry Name="PolarizeMono12Packed" NameSpace="Custom">
      <Value>2165047302</Value>
    </EnumEntry>
    <EnumEntry Name="PolarizeMono16" NameSpace="Custom">
      <Value>2165309447</Value>
    </EnumEntry>
    <pValue>PixelFormatRegister</pValue>
  </Enumeration>

  <IntReg Name="PixelFormatRegister" NameSpace="Custom">
    <Visibility>Invisible</Visibility>
    <Address>0x128</Address>
    <Length>4</Length>
    <AccessMode>RW</AccessMode>
    <pPort>Device</pPort>
    <Sign>Unsigned</Sign>
    <Endianess>BigEndian</Endianess>
  </IntReg>

  <IntSwissKnife Name="PixelSize" NameSpace="Standard">
    <ToolTip>Bits per pixel of the current PixelFormat.</ToolTip>
    <pVariable Name="PF">PixelFormatRegister</pVariable>
    <Formula>(PF >> 16) &amp; 0xFF</Formula>
  </IntSwissKnife>

  <!-- =========================================================== Acquisition control -->

  <Category Name="AcquisitionControl" NameSpace="Standard">
    <pFeature>AcquisitionMode</pFeature>
    <pFeature>AcquisitionStart</pFeature>
    <pFeature>AcquisitionStop</pFeature>
    <pFeature>AcquisitionFrameRateEnable</pFeature>
    <pFeature>AcquisitionFrameRate</pFeature>
    <pFeature>ExposureAuto</pFeature>
    <pFeature>ExposureTime</pFeature>
    <pFeature>TriggerSelector</pFeature>
    <pFeature>TriggerMode</pFeature>
    <pFeature>TriggerSource</pFeature>
    <pFeature>TriggerActivation</pFeature>
    <pFeature>TriggerDelay</pFeature>
    <pFeature>TriggerSoftware</pFeature>
  </Category>

  <Enumeration Name="AcquisitionMode" NameSpace="Standard">
    <ToolTip>Acquisition mode of the device.</ToolTip>
    <EnumEntry Name="Continuous" NameSpace="Standard">
      <Value>1</Value>
    </EnumEntry>
    <pValue>AcquisitionModeRegister</pValue>
  </Enumeration>

  <IntReg Name="AcquisitionModeRegister" NameSpace="Custom">
    <Visibility>Invisible</Visibility>
    <Address>0x12c</Address>
    <Length>4</Length>
    <AccessMode>RW</AccessMode>
    <pPort>Device</pPort>
    <Sign>Unsigned</Sign>
    <Endianess>BigEndian</Endianess>
  </IntReg>

  <Command Name="AcquisitionStart" NameSpace="Standard">
    <ToolTip>Starts the acquisition of the device.</ToolTip>
    <pValue>AcquisitionRegister</pValue>
    <CommandValue>1</CommandValue>
  </Command>

  <Command Name="AcquisitionStop" NameSpace="Standard">
    <ToolTip>Stops the acquisition of the device.</ToolTip>
    <pValue>AcquisitionRegister</pValue>
    <CommandValue>0</CommandValue>
  </Command>

  <IntReg Name="AcquisitionRegister" NameSpace="Custom">
    <Visibility>Invisible</Visibility>
    <Address>0x124</Address>
    <Length>4</Length>
    <AccessMode>RW</AccessMode>
    <pPort>Device</pPort>
    <Sign>Unsigned</Sign>
    <Endianess>BigEndian</Endianess>
  </IntReg>

  <Boolean Name="AcquisitionFrameRateEnable" NameSpace="Standard">
    <ToolTip>Accepted for compatibility; the frame rate always applies.</ToolTip>
    <pValue>AcquisitionFrameRateEnableRegister</pValue>
    <OnValue>1</OnValue>
    <OffValue>0</OffValue>
  </Boolean>

  <IntReg Name="AcquisitionFrameRateEnableRegister" NameSpace="Custom">
    <Visibility>Invisible</Visibility>
    <Address>0x810c</Address>
    <Length>4</Length>
    <AccessMode>RW</AccessMode>
    <pPort>Device</pPort>
    <Sign>Unsigned</Sign>
    <Endianess>BigEndian</Endianess>
  </IntReg>

  <Float Name="AcquisitionFrameRate" NameSpace="Standard">
    <ToolTip>Frame rate in Hz (an upper bound: a frame the host cannot render in time is late).</ToolTip>
    <pValue>AcquisitionFrameRateConverter</pValue>
    <Min>1</Min>
    <Max>1000</Max>
    <Unit>Hz</Unit>
  </Float>

  <Converter Name="AcquisitionFrameRateConverter" NameSpace="Custom">
    <!-- register: frame period in microseconds, rounded to nearest -->
    <FormulaTo>1000000 / FROM + 0.5</FormulaTo>
    <FormulaFrom>1000000 / TO</FormulaFrom>
    <pValue>AcquisitionFramePeriodRegister</pValue>
  </Converter>

  <IntReg Name="AcquisitionFramePeriodRegister" NameSpace="Custom">
    <Visibility>Invisible</Visibility>
    <Address>0x138</Address>
    <Length>4</Length>
    <AccessMode>RW</AccessMode>
    <pPort>Device</pPort>
    <Sign>Unsigned</Sign>
    <Endianess>BigEndian</Endianess>
  </IntReg>

  <Enumeration Name="ExposureAuto" NameSpace="Standard">
    <ToolTip>Automatic exposure (not simulated).</ToolTip>
    <EnumEntry Name="Off" NameSpace="Standard">
      <Value>0</Value>
    </EnumEntry>
    <Value>0</Value>
  </Enumeration>

  <Float Name="ExposureTime" NameSpace="Standard">
    <ToolTip>Exposure time in microseconds; the image scales with it (10000 us is nominal).</ToolTip>
    <pValue>ExposureTimeConverter</pValue>
    <Min>20</Min>
    <Max>1000000</Max>
    <Unit>us</Unit>
  </Float>

  <Converter Name="ExposureTimeConverter" NameSpace="Custom">
    <FormulaTo>FROM + 0.5</FormulaTo>
    <FormulaFrom>TO</FormulaFrom>
    <pValue>ExposureTimeRegister</pValue>
  </Converter>

  <IntReg Name="ExposureTimeRegister" NameSpace="Custom">
    <Visibility>Invisible</Visibility>
    <Address>0x120</Address>
    <Length>4</Length>
    <AccessMode>RW</AccessMode>
    <pPort>Device</pPort>
    <Sign>Unsigned</Sign>
    <Endianess>BigEndian</Endianess>
  </IntReg>

  <Enumeration Name="TriggerSelector" NameSpace="Standard">
    <ToolTip>Trigger to configure.</ToolTip>
    <EnumEntry Name="FrameStart" NameSpace="Standard">
      <Value>0</Value>
    </EnumEntry>
    <Value>0</Value>
  </Enumeration>

  <Enumeration Name="TriggerMode" NameSpace="Standard">
    <ToolTip>Off: free running at AcquisitionFrameRate. On: one frame per trigger.</ToolTip>
    <EnumEntry Name="Off" NameSpace="Standard">
      <Value>0</Value>
    </EnumEntry>
    <EnumEntry Name="On" NameSpace="Standard">
      <Value>1</Value>
    </EnumEntry>
    <pValue>TriggerModeRegister</pValue>
  </Enumeration>

  <IntReg Name="TriggerModeRegister" NameSpace="Custom">
    <Visibility>Invisible</Visibility>
    <Address>0x300</Address>
    <Length>4</Length>
    <AccessMode>RW</AccessMode>
    <pPort>Device</pPort>
    <Sign>Unsigned</Sign>
    <Endianess>BigEndian</Endianess>
  </IntReg>

  <Enumeration Name="TriggerSource" NameSpace="Standard">
    <ToolTip>Software: TriggerSoftware starts a frame. Line0..Line3: an edge on that line (polar-fake-camera's SIGUSR1 is a rising and SIGUSR2 a falling edge on its --trigger-line).</ToolTip>
    <EnumEntry Name="Line0" NameSpace="Standard">
      <Value>0</Value>
    </EnumEntry>
    <EnumEntry Name="Line1" NameSpace="Standard">
      <Value>1</Value>
    </EnumEntry>
    <EnumEntry Name="Line2" NameSpace="Standard">
      <Value>2</Value>
    </EnumEntry>
    <EnumEntry Name="Line3" NameSpace="Standard">
      <Value>3</Value>
    </EnumEntry>
    <EnumEntry Name="Software" NameSpace="Standard">
      <Value>4</Value>
    </EnumEntry>
    <pValue>TriggerSourceRegister</pValue>
  </Enumeration>

  <IntReg Name="TriggerSourceRegister" NameSpace="Custom">
    <Visibility>Invisible</Visibility>
    <Address>0x8300</Address>
    <Length>4</Length>
    <AccessMode>RW</AccessMode>
    <pPort>Device</pPort>
    <Sign>Unsigned</Sign>
    <Endianess>BigEndian</Endianess>
  </IntReg>

  <Enumeration Name="TriggerActivation" NameSpace="Standard">
    <ToolTip>Edge of the trigger line that starts a frame.</ToolTip>
    <EnumEntry Name="RisingEdge" NameSpace="Standard">
      <Value>0</Value>
    </EnumEntry>
    <EnumEntry Name="FallingEdge" NameSpace="Standard">
      <Value>1</Value>
    </EnumEntry>
    <pValue>TriggerActivationRegister</pValue>
  </Enumeration>

  <IntReg Name="TriggerActivationRegister" NameSpace="Custom">
    <Visibility>Invisible</Visibility>
    <Address>0x8304</Address>
    <Length>4</Length>
    <AccessMode>RW</AccessMode>
    <pPort>Device</pPort>
    <Sign>Unsigned</Sign>
    <Endianess>BigEndian</Endianess>
  </IntReg>

  <Float Name="TriggerDelay" NameSpace="Standard">
    <ToolTip>Delay in microseconds from an accepted trigger to the start of the exposure; the frame leaves once its exposure (ExposureTime) is over and is stamped with the exposure start.</ToolTip>
    <pValue>TriggerDelayConverter</pValue>
    <Min>0</Min>
    <Max>10000000</Max>
    <Unit>us</Unit>
  </Float>

  <Converter Name="TriggerDelayConverter" NameSpace="Custom">
    <FormulaTo>FROM + 0.5</FormulaTo>
    <FormulaFrom>TO</FormulaFrom>
    <pValue>TriggerDelayRegister</pValue>
  </Converter>

  <IntReg Name="TriggerDelayRegister" NameSpace="Custom">
    <Visibility>Invisible</Visibility>
    <Address>0x8308</Address>
    <Length>4</Length>
    <AccessMode>RW</AccessMode>
    <pPort>Device</pPort>
    <Sign>Unsigned</Sign>
    <Endianess>BigEndian</Endianess>
  </IntReg>

  <Command Name="TriggerSoftware" NameSpace="Standard">
    <ToolTip>Starts one frame when TriggerMode is On and TriggerSource is Software; ignored (counted as rejected) otherwise, and while the previous triggered frame is not sent yet (counted as overlapped).</ToolTip>
    <pValue>TriggerSoftwareRegister</pValue>
    <CommandValue>1</CommandValue>
  </Command>

  <IntReg Name="TriggerSoftwareRegister" NameSpace="Custom">
    <Visibility>Invisible</Visibility>
    <Address>0x830c</Address>
    <Length>4</Length>
    <AccessMode>RW</AccessMode>
    <pPort>Device</pPort>
    <Sign>Unsigned</Sign>
    <Endianess>BigEndian</Endianess>
  </IntReg>

  <!-- ================================================================ Analog control -->

  <Category Name="AnalogControl" NameSpace="Standard">
    <pFeature>GainSelector</pFeature>
    <pFeature>GainAuto</pFeature>
    <pFeature>Gain</pFeature>
  </Category>

  <Enumeration Name="GainSelector" NameSpace="Standard">
    <ToolTip>Gain to configure.</ToolTip>
    <EnumEntry Name="All" NameSpace="Standard">
      <Value>0</Value>
    </EnumEntry>
    <Value>0</Value>
  </Enumeration>

  <Enumeration Name="GainAuto" NameSpace="Standard">
    <ToolTip>Automatic gain (not simulated).</ToolTip>
    <EnumEntry Name="Off" NameSpace="Standard">
      <Value>1</Value>
    </EnumEntry>
    <pValue>GainAutoRegister</pValue>
  </Enumeration>

  <IntReg Name="GainAutoRegister" NameSpace="Custom">
    <Visibility>Invisible</Visibility>
    <Address>0x114</Address>
    <Length>4</Length>
    <AccessMode>RW</AccessMode>
    <pPort>Device</pPort>
    <Sign>Unsigned</Sign>
    <Endianess>BigEndian</Endianess>
  </IntReg>

  <Float Name="Gain" NameSpace="Standard">
    <ToolTip>Analog gain in dB; the image scales by 10^(Gain/20).</ToolTip>
    <pValue>GainConverter</pValue>
    <Min>0</Min>
    <Max>48</Max>
    <Unit>dB</Unit>
  </Float>

  <Converter Name="GainConverter" NameSpace="Custom">
    <!-- register: hundredths of a dB, rounded to nearest -->
    <FormulaTo>FROM * 100 + 0.5</FormulaTo>
    <FormulaFrom>TO / 100</FormulaFrom>
    <pValue>GainRegister</pValue>
  </Converter>

  <IntReg Name="GainRegister" NameSpace="Custom">
    <Visibility>Invisible</Visibility>
    <Address>0x110</Address>
    <Length>4</Length>
    <AccessMode>RW</AccessMode>
    <pPort>Device</pPort>
    <Sign>Unsigned</Sign>
    <Endianess>BigEndian</Endianess>
  </IntReg>

  <!-- ======================================================= Transport layer control -->

  <Category Name="TransportLayerControl" NameSpace="Standard">
    <pFeature>PayloadSize</pFeature>
    <pFeature>GevCurrentIPAddress</pFeature>
    <pFeature>GevHeartbeatTimeout</pFeature>
    <pFeature>GevTimestampTickFrequency</pFeature>
    <pFeature>GevSCPSPacketSize</pFeature>
    <pFeature>GevSCPD</pFeature>
    <pFeature>GevIEEE1588</pFeature>
    <pFeature>GevIEEE1588Status</pFeature>
    <pFeature>PtpControl</pFeature>
  </Category>

  <Category Name="PtpControl" NameSpace="Standard">
    <pFeature>PtpEnable</pFeature>
    <pFeature>PtpStatus</pFeature>
    <pFeature>PtpOffsetFromMaster</pFeature>
    <pFeature>PtpDataSetLatch</pFeature>
  </Category>

  <Boolean Name="PtpEnable" NameSpace="Standard">
    <ToolTip>Enables the simulated IEEE 1588 port: Listening, Uncalibrated, then Slave after polar-fake-camera's --ptp-lock-s (Master at once with --ptp-master); frames are then stamped with the PTP clock.</ToolTip>
    <pValue>PtpEnableRegister</pValue>
    <OnValue>1</OnValue>
    <OffValue>0</OffValue>
  </Boolean>

  <Boolean Name="GevIEEE1588" NameSpace="Standard">
    <ToolTip>PtpEnable under its GigE Vision name (the same register).</ToolTip>
    <pValue>PtpEnableRegister</pValue>
    <OnValue>1</OnValue>
    <OffValue>0</OffValue>
  </Boolean>

  <IntReg Name="PtpEnableRegister" NameSpace="Custom">
    <Visibility>Invisible</Visibility>
    <Address>0x8400</Address>
    <Length>4</Length>
    <AccessMode>RW</AccessMode>
    <pPort>Device</pPort>
    <Sign>Unsigned</Sign>
    <Endianess>BigEndian</Endianess>
  </IntReg>

  <Enumeration Name="PtpStatus" NameSpace="Standard">
    <ToolTip>IEEE 1588 port state, as latched by PtpDataSetLatch (values: the IEEE 1588 portState numbers).</ToolTip>
    <EnumEntry Name="Initializing" NameSpace="Standard">
      <Value>1</Value>
    </EnumEntry>
    <EnumEntry Name="Faulty" NameSpace="Standard">
      <Value>2</Value>
    </EnumEntry>
    <EnumEntry Name="Disabled" NameSpace="Standard">
      <Value>3</Value>
    </EnumEntry>
    <EnumEntry Name="Listening" NameSpace="Standard">
      <Value>4</Value>
    </EnumEntry>
    <EnumEntry Name="PreMaster" NameSpace="Standard">
      <Value>5</Value>
    </EnumEntry>
    <EnumEntry Name="Master" NameSpace="Standard">
      <Value>6</Value>
    </EnumEntry>
    <EnumEntry Name="Passive" NameSpace="Standard">
      <Value>7</Value>
    </EnumEntry>
    <EnumEntry Name="Uncalibrated" NameSpace="Standard">
      <Value>8</Value>
    </EnumEntry>
    <EnumEntry Name="Slave" NameSpace="Standard">
      <Value>9</Value>
    </EnumEntry>
    <pValue>PtpStatusRegister</pValue>
  </Enumeration>

  <Enumeration Name="GevIEEE1588Status" NameSpace="Standard">
    <ToolTip>PtpStatus under its GigE Vision name (the same register).</ToolTip>
    <EnumEntry Name="Initializing" NameSpace="Standard">
      <Value>1</Value>
    </EnumEntry>
    <EnumEntry Name="Faulty" NameSpace="Standard">
      <Value>2</Value>
    </EnumEntry>
    <EnumEntry Name="Disabled" NameSpace="Standard">
      <Value>3</Value>
    </EnumEntry>
    <EnumEntry Name="Listening" NameSpace="Standard">
      <Value>4</Value>
    </EnumEntry>
    <EnumEntry Name="PreMaster" NameSpace="Standard">
      <Value>5</Value>
    </EnumEntry>
    <EnumEntry Name="Master" NameSpace="Standard">
      <Value>6</Value>
    </EnumEntry>
    <EnumEntry Name="Passive" NameSpace="Standard">
      <Value>7</Value>
    </EnumEntry>
    <EnumEntry Name="Uncalibrated" NameSpace="Standard">
      <Value>8</Value>
    </EnumEntry>
    <EnumEntry Name="Slave" NameSpace="Standard">
      <Value>9</Value>
    </EnumEntry>
    <pValue>PtpStatusRegister</pValue>
  </Enumeration>

  <IntReg Name="PtpStatusRegister" NameSpace="Custom">
    <Visibility>Invisible</Visibility>
    <Address>0x8404</Address>
    <Length>4</Length>
    <AccessMode>RO</AccessMode>
    <pPort>Device</pPort>
    <Sign>Unsigned</Sign>
    <Endianess>BigEndian</Endianess>
  </IntReg>

  <IntReg Name="PtpOffsetFromMaster" NameSpace="Standard">
    <ToolTip>Offset of this camera's clock from the master's (slave minus master) in ns, as latched by PtpDataSetLatch; 0 unless Slave.</ToolTip>
    <Address>0x8408</Address>
    <Length>4</Length>
    <AccessMode>RO</AccessMode>
    <pPort>Device</pPort>
    <Sign>Signed</Sign>
    <Endianess>BigEndian</Endianess>
  </IntReg>

  <Command Name="PtpDataSetLatch" NameSpace="Standard">
    <ToolTip>Latches the live PtpStatus and PtpOffsetFromMaster into their registers: execute it, then read them. polar-fake-camera notices the command on its next millisecond tick and refreshes the latched values on every tick too, so a read right after the command gives values at most about 1 ms old.</ToolTip>
    <pValue>PtpDataSetLatchRegister</pValue>
    <CommandValue>1</CommandValue>
  </Command>

  <IntReg Name="PtpDataSetLatchRegister" NameSpace="Custom">
    <Visibility>Invisible</Visibility>
    <Address>0x840c</Address>
    <Length>4</Length>
    <AccessMode>RW</AccessMode>
    <pPort>Device</pPort>
    <Sign>Unsigned</Sign>
    <Endianess>BigEndian</Endianess>
  </IntReg>


  <IntSwissKnife Name="PayloadSize" NameSpace="Standard">
    <ToolTip>Bytes of one frame.</ToolTip>
    <pVariable Name="W">WidthRegister</pVariable>
    <pVariable Name="H">HeightRegister</pVariable>
    <pVariable Name="PF">PixelFormatRegister</pVariable>
    <Formula>W * H * ((PF >> 16) &amp; 0xFF) / 8</Formula>
  </IntSwissKnife>

  <Integer Name="TLParamsLocked" NameSpace="Standard">
    <ToolTip>Set by the host while it streams; locks the image format.</ToolTip>
    <Visibility>Invisible</Visibility>
    <Value>0</Value>
    <Min>0</Min>
    <Max>1</Max>
  </Integer>

  <IntReg Name="GevCurrentIPAddress" NameSpace="Standard">
    <ToolTip>IP address of the device.</ToolTip>
    <Address>0x24</Address>
    <Length>4</Length>
    <AccessMode>RO</AccessMode>
    <pPort>Device</pPort>
    <Sign>Unsigned</Sign>
    <Endianess>BigEndian</Endianess>
  </IntReg>

  <Integer Name="GevHeartbeatTimeout" NameSpace="Standard">
    <ToolTip>Control channel heartbeat timeout in milliseconds.</ToolTip>
    <pValue>GevHeartbeatTimeoutRegister</pValue>
    <Min>500</Min>
    <Max>60000</Max>
    <Unit>ms</Unit>
  </Integer>

  <IntReg Name="GevHeartbeatTimeoutRegister" NameSpace="Custom">
    <Visibility>Invisible</Visibility>
    <Address>0x938</Address>
    <Length>4</Length>
    <AccessMode>RW</AccessMode>
    <pPort>Device</pPort>
    <Sign>Unsigned</Sign>
    <Endianess>BigEndian</Endianess>
  </IntReg>

  <IntReg Name="GevTimestampTickFrequency" NameSpace="Standard">
    <ToolTip>Ticks per second of the device timestamp (the fake camera stamps in nanoseconds).</ToolTip>
    <Address>0x940</Address>
    <Length>4</Length>
    <AccessMode>RO</AccessMode>
    <pPort>Device</pPort>
    <Sign>Unsigned</Sign>
    <Endianess>BigEndian</Endianess>
  </IntReg>

  <!-- Stream channel 0 packet size: low 16 bits of the bootstrap register. -->
  <Integer Name="GevSCPSPacketSize" NameSpace="Standard">
    <ToolTip>Size of the stream packets in bytes, IP and UDP headers included.</ToolTip>
    <pIsLocked>TLParamsLocked</pIsLocked>
    <pValue>GevSCPSPacketSizeRegister</pValue>
    <Min>576</Min>
    <Max>16404</Max>
    <Inc>4</Inc>
  </Integer>

  <MaskedIntReg Name="GevSCPSPacketSizeRegister" NameSpace="Custom">
    <Visibility>Invisible</Visibility>
    <Address>0xd04</Address>
    <Length>4</Length>
    <AccessMode>RW</AccessMode>
    <pPort>Device</pPort>
    <LSB>31</LSB>
    <MSB>16</MSB>
    <Sign>Unsigned</Sign>
    <Endianess>BigEndian</Endianess>
  </MaskedIntReg>

  <Integer Name="GevSCPD" NameSpace="Standard">
    <ToolTip>Inter-packet delay (stored, not simulated).</ToolTip>
    <pValue>GevSCPDRegister</pValue>
    <Min>0</Min>
    <Max>100000</Max>
  </Integer>

  <IntReg Name="GevSCPDRegister" NameSpace="Custom">
    <Visibility>Invisible</Visibility>
    <Address>0xd08</Address>
    <Length>4</Length>
    <AccessMode>RW</AccessMode>
    <pPort>Device</pPort>
    <Sign>Unsigned</Sign>
    <Endianess>BigEndian</Endianess>
  </IntReg>

  <!-- ========================================================= polar-fake-camera state -->

  <Category Name="PolarFakeControl" NameSpace="Custom">
    <pFeature>PolarSceneName</pFeature>
    <pFeature>PolarSceneSeed</pFeature>
    <pFeature>PolarFrameIndex</pFeature>
  </Category>

  <StringReg Name="PolarSceneName" NameSpace="Custom">
    <ToolTip>Synthetic scene rendered (the --scene option).</ToolTip>
    <Address>0x8200</Address>
    <Length>32</Length>
    <AccessMode>RO</AccessMode>
    <pPort>Device</pPort>
  </StringReg>

  <Integer Name="PolarSceneSeed" NameSpace="Custom">
    <ToolTip>Seed of the scene (the --seed option, low 63 bits).</ToolTip>
    <pValue>PolarSceneSeedFormula</pValue>
  </Integer>

  <IntSwissKnife Name="PolarSceneSeedFormula" NameSpace="Custom">
    <pVariable Name="HI">PolarSceneSeedHigh</pVariable>
    <pVariable Name="LO">PolarSceneSeedLow</pVariable>
    <Formula>(HI &lt;&lt; 32) | LO</Formula>
  </IntSwissKnife>

  <IntReg Name="PolarSceneSeedHigh" NameSpace="Custom">
    <Visibility>Invisible</Visibility>
    <Address>0x8118</Address>
    <Length>4</Length>
    <AccessMode>RO</AccessMode>
    <pPort>Device</pPort>
    <Sign>Unsigned</Sign>
    <Endianess>BigEndian</Endianess>
  </IntReg>

  <IntReg Name="PolarSceneSeedLow" NameSpace="Custom">
    <Visibility>Invisible</Visibility>
    <Address>0x811c</Address>
    <Length>4</Length>
    <AccessMode>RO</AccessMode>
    <pPort>Device</pPort>
    <Sign>Unsigned</Sign>
    <Endianess>BigEndian</Endianess>
  </IntReg>

  <Integer Name="PolarFrameIndex" NameSpace="Custom">
    <ToolTip>Scene frame index of the last frame produced (see tests/fake-camera/frame_index.h).</ToolTip>
    <pValue>PolarFrameIndexFormula</pValue>
  </Integer>

  <IntSwissKnife Name="PolarFrameIndexFormula" NameSpace="Custom">
    <pVariable Name="HI">PolarFrameIndexHigh</pVariable>
    <pVariable Name="LO">PolarFrameIndexLow</pVariable>
    <Formula>(HI &lt;&lt; 32) | LO</Formula>
  </IntSwissKnife>

  <IntReg Name="PolarFrameIndexHigh" NameSpace="Custom">
    <Visibility>Invisible</Visibility>
    <Address>0x8110</Address>
    <Length>4</Length>
    <AccessMode>RO</AccessMode>
    <pPort>Device</pPort>
    <Sign>Unsigned</Sign>
    <Endianess>BigEndian</Endianess>
  </IntReg>

  <IntReg Name="PolarFrameIndexLow" NameSpace="Custom">
    <Visibility>Invisible</Visibility>
    <Address>0x8114</Address>
    <Length>4</Length>
    <AccessMode>RO</AccessMode>
    <pPort>Device</pPort>
    <Sign>Unsigned</Sign>
    <Endianess>BigEndian</Endianess>
  </IntReg>

  <Port Name="Device" NameSpace="Standard"/>

</RegisterDescription>
