<?xml version="1.0" encoding="utf-8"?>
<project xmlns="http://www.plcopen.org/xml/tc6_0201" xmlns:xhtml="http://www.w3.org/1999/xhtml">
  <fileHeader companyName="plclab" productName="plclab" productVersion="1"
    creationDateTime="2026-01-01T00:00:00"/>
  <contentHeader name="mixer"/>
  <types><dataTypes/><pous>

<pou name="Mixer" pouType="program">
    <interface><localVars>
      <variable name="start"><type><BOOL/></type></variable>
      <variable name="stop"><type><BOOL/></type></variable>
      <variable name="full"><type><BOOL/></type></variable>
      <variable name="level"><type><REAL/></type></variable>
      <variable name="valve"><type><BOOL/></type></variable>
      <variable name="horn"><type><BOOL/></type></variable>
      <variable name="n"><type><INT/></type></variable>
    </localVars></interface>
  <actions>
    <action name="Open"><body><ST><xhtml:p><![CDATA[valve := TRUE;]]></xhtml:p></ST></body></action>
    <action name="Alarm"><body><ST><xhtml:p><![CDATA[horn := TRUE;]]></xhtml:p></ST></body></action>
  </actions>
  <transitions>
    <transition name="Filled"><body><ST><xhtml:p><![CDATA[:= level > 90.0;]]></xhtml:p></ST></body>
      </transition>
    <transition name="Done"><body><ST>
      <xhtml:p><![CDATA[Done := FALSE; IF HEAT.T > T#5s THEN Done := TRUE; END_IF;]]></xhtml:p></ST>
      </body></transition>
  </transitions>
  <body><SFC>
    <step localId="1" name="Idle" initialStep="true" height="34" width="90">
      <position x="241" y="14"/><connectionPointOut formalParameter=""><relPosition x="45" y="34"/>
        </connectionPointOut>
    </step>
    <selectionDivergence localId="2" height="1" width="300"><position x="140" y="80"/><connectionPointIn><relPosition x="10" y="0"/><connection refLocalId="1"/></connectionPointIn>
      <connectionPointOut formalParameter=""><relPosition x="0" y="1"/></connectionPointOut>
      <connectionPointOut formalParameter=""><relPosition x="300" y="1"/></connectionPointOut>
    </selectionDivergence>
    <transition localId="3" height="2" width="20"><position x="130" y="120"/><connectionPointIn><relPosition x="10" y="0"/><connection refLocalId="2"/></connectionPointIn>
      <connectionPointOut><relPosition x="10" y="2"/></connectionPointOut><condition><inline name=""><ST><xhtml:p><![CDATA[start AND NOT stop]]></xhtml:p></ST></inline></condition>
    </transition>
    <transition localId="4" height="2" width="20" priority="1"><position x="430" y="120"/><connectionPointIn><relPosition x="10" y="0"/><connection refLocalId="2"/></connectionPointIn>
      <connectionPointOut><relPosition x="10" y="2"/></connectionPointOut><condition><inline name=""><ST><xhtml:p><![CDATA[stop]]></xhtml:p></ST></inline></condition>
    </transition>
    <jumpStep localId="5" targetName="Idle" height="13" width="12"><position x="434" y="160"/>
      <connectionPointIn><relPosition x="10" y="0"/><connection refLocalId="4"/></connectionPointIn></jumpStep>
    <step localId="6" name="Fill" initialStep="false" height="30" width="80">
      <position x="100" y="180"/><connectionPointIn><relPosition x="10" y="0"/><connection refLocalId="3"/></connectionPointIn>
      <connectionPointOut formalParameter=""><relPosition x="40" y="30"/></connectionPointOut>
      <connectionPointOutAction formalParameter=""><relPosition x="80" y="15"/></connectionPointOutAction>
    </step>
    <actionBlock localId="7" height="60" width="200"><position x="220" y="180"/><connectionPointIn><relPosition x="10" y="0"/><connection refLocalId="6"/></connectionPointIn>
      <action localId="0" qualifier="N"><relPosition x="0" y="0"/><reference name="Open"/></action>
      <action localId="0" qualifier="L" duration="T#2s" indicator="horn"><relPosition x="0" y="30"/>
        <reference name="Alarm"/></action>
      <action localId="0"><relPosition x="0" y="0"/><inline><ST><xhtml:p><![CDATA[n := n + 1;]]>
        </xhtml:p></ST></inline></action>
    </actionBlock>
    <transition localId="8" height="2" width="20"><position x="130" y="250"/><connectionPointIn><relPosition x="10" y="0"/><connection refLocalId="6"/></connectionPointIn>
      <connectionPointOut><relPosition x="10" y="2"/></connectionPointOut><condition>
        <reference name="Filled"/></condition>
    </transition>
    <simultaneousDivergence localId="9" height="3" width="300"><position x="140" y="270"/><connectionPointIn><relPosition x="10" y="0"/><connection refLocalId="8"/></connectionPointIn>
      <connectionPointOut formalParameter=""><relPosition x="0" y="3"/></connectionPointOut>
      <connectionPointOut formalParameter=""><relPosition x="300" y="3"/></connectionPointOut>
    </simultaneousDivergence>
    <step localId="10" name="Heat" height="30" width="80"><position x="100" y="300"/><connectionPointIn><relPosition x="10" y="0"/><connection refLocalId="9"/></connectionPointIn>
      <connectionPointOut formalParameter=""><relPosition x="40" y="30"/></connectionPointOut></step>
    <step localId="11" name="Stir" height="30" width="80"><position x="400" y="300"/><connectionPointIn><relPosition x="10" y="0"/><connection refLocalId="9"/></connectionPointIn>
      <connectionPointOut formalParameter=""><relPosition x="40" y="30"/></connectionPointOut></step>
    <simultaneousConvergence localId="12" height="3" width="300"><position x="140" y="350"/>
      <connectionPointIn><relPosition x="10" y="0"/><connection refLocalId="10"/></connectionPointIn><connectionPointIn><relPosition x="10" y="0"/><connection refLocalId="11"/></connectionPointIn><connectionPointOut><relPosition x="0" y="3"/></connectionPointOut>
    </simultaneousConvergence>
    <transition localId="13" height="2" width="20"><position x="130" y="370"/><connectionPointIn><relPosition x="10" y="0"/><connection refLocalId="12"/></connectionPointIn>
      <connectionPointOut><relPosition x="10" y="2"/></connectionPointOut><condition>
        <reference name="Done"/></condition>
    </transition>
    <step localId="14" name="Drain" height="30" width="80"><position x="100" y="400"/><connectionPointIn><relPosition x="10" y="0"/><connection refLocalId="13"/></connectionPointIn>
      <connectionPointOut formalParameter=""><relPosition x="40" y="30"/></connectionPointOut></step>
    <leftPowerRail localId="20" height="40" width="3"><position x="20" y="440"/>
      <connectionPointOut formalParameter=""><relPosition x="3" y="20"/></connectionPointOut>
        </leftPowerRail>
    <contact localId="21" height="15" width="21" negated="true"><position x="60" y="452"/>
      <connectionPointIn><relPosition x="10" y="0"/><connection refLocalId="20"/></connectionPointIn><connectionPointOut><relPosition x="21" y="7"/></connectionPointOut>
        <variable>full</variable></contact>
    <transition localId="15" height="2" width="20"><position x="130" y="460"/><connectionPointIn><relPosition x="10" y="0"/><connection refLocalId="14"/></connectionPointIn>
      <connectionPointOut><relPosition x="10" y="2"/></connectionPointOut><condition><connectionPointIn><relPosition x="10" y="0"/><connection refLocalId="21"/></connectionPointIn>
        </condition>
    </transition>
    <jumpStep localId="16" targetName="Idle" height="13" width="12"><position x="134" y="490"/>
      <connectionPointIn><relPosition x="10" y="0"/><connection refLocalId="15"/></connectionPointIn></jumpStep>
  </SFC></body>
</pou>
  </pous></types>
  <instances><configurations/></instances>
</project>
