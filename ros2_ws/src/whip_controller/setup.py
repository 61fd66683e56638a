from setuptools import find_packages, setup

package_name = 'whip_controller'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='Whip project maintainers',
    maintainer_email='maintainers@whip-project.org',
    description=(
        'Joint impedance controller following a minimum-jerk virtual trajectory, and its '
        'ROS 2 node.'
    ),
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'impedance_controller = whip_controller:main',
        ],
    },
)
